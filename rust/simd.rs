//! Which instruction set the time march runs on, chosen when the core first marches.
//!
//! The crate is built for the baseline of its target (x86-64: SSE2), so that one wheel runs on
//! any CPU; the march ([`crate::stepper::Stepper::march`]) is compiled three more times inside it,
//! with AVX-512, with AVX2 and FMA, and for the baseline, and the best one the CPU has is picked
//! at run time. The environment variable `PEMTRACK_SIMD` (`avx512`, `avx2` or `generic`) forces a
//! path; one the CPU lacks, or an unknown name, is an error when the module loads.
//!
//! Every path performs the same floating-point operations in the same order (fused multiply–adds
//! included: on a CPU without FMA the generic path computes them in software), so all paths give
//! bitwise the same numbers; they differ only in how many columns one instruction carries.

use crate::error::{CoreError, Result};
use std::sync::OnceLock;

/// An instruction-set path of the march.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SimdPath {
    /// AVX-512 (F, VL, DQ) with AVX2 and FMA: one 512-bit register a lane of 8 columns
    Avx512,
    /// AVX2 and FMA: two 256-bit registers a lane
    Avx2,
    /// the target's baseline (x86-64: SSE2; other targets: their default features)
    Generic,
}

impl SimdPath {
    pub const ALL: [SimdPath; 3] = [SimdPath::Avx512, SimdPath::Avx2, SimdPath::Generic];

    pub fn name(self) -> &'static str {
        match self {
            SimdPath::Avx512 => "avx512",
            SimdPath::Avx2 => "avx2",
            SimdPath::Generic => "generic",
        }
    }

    /// Whether this CPU can run the path.
    pub fn supported(self) -> bool {
        match self {
            SimdPath::Generic => true,
            #[cfg(target_arch = "x86_64")]
            SimdPath::Avx2 => is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma"),
            #[cfg(target_arch = "x86_64")]
            SimdPath::Avx512 => {
                SimdPath::Avx2.supported()
                    && is_x86_feature_detected!("avx512f")
                    && is_x86_feature_detected!("avx512vl")
                    && is_x86_feature_detected!("avx512dq")
            }
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    /// The fastest path this CPU supports.
    pub fn best() -> SimdPath {
        SimdPath::ALL
            .into_iter()
            .find(|p| p.supported())
            .unwrap_or(SimdPath::Generic)
    }

    /// Lanes a row of the march that keep a block fastest on this path (PEM's block width,
    /// Monte Carlo's sub-block width). The fused pass and the sweeps keep two rows' accumulators
    /// in registers, plus the two rows' coefficients and the source row being read: rows of 4
    /// lanes need 8 of AVX-512's 32 vector registers but 16 accumulators of AVX2's 16 (spilling),
    /// rows of 3 lanes 12 + 2 + 1 of AVX2's 16. On a Zen 3 machine (`benches/march_cycles.rs`
    /// with `NL=2, 3, 4`) AVX2 marches a column 1.1x faster in rows of 3 lanes than of 2, and
    /// 1.4x faster in rows of 2 than of 4; on AVX-512, 4 lanes were the fastest of 1, 2 and 4.
    /// The generic path takes 2 by the register count, not measured: AArch64's 32 registers of
    /// 128 bits hold as many `f64` as AVX2's 16 of 256 (on x86-64 without FMA the path is slow
    /// at any width).
    pub fn march_lanes(self) -> usize {
        match self {
            SimdPath::Avx512 => 4,
            SimdPath::Avx2 => 3,
            SimdPath::Generic => 2,
        }
    }

    /// The path named `name` (`PEMTRACK_SIMD`), if this CPU supports it.
    pub fn parse(name: &str) -> Result<SimdPath> {
        let path = SimdPath::ALL
            .into_iter()
            .find(|p| p.name() == name)
            .ok_or_else(|| {
                CoreError::invalid(
                    "PEMTRACK_SIMD",
                    format!("must be one of 'avx512', 'avx2', 'generic', got {name:?}"),
                )
            })?;
        if !path.supported() {
            let here: Vec<&str> = SimdPath::ALL
                .into_iter()
                .filter(|p| p.supported())
                .map(|p| p.name())
                .collect();
            return Err(CoreError::invalid(
                "PEMTRACK_SIMD",
                format!(
                    "{name:?} is not supported by this CPU (it supports: {})",
                    here.join(", ")
                ),
            ));
        }
        Ok(path)
    }
}

static SELECTED: OnceLock<Result<SimdPath>> = OnceLock::new();

/// Columns of a block of the march on the selected path, within `block_columns`: rows of
/// [`SimdPath::march_lanes`] lanes.
pub fn march_columns(block_columns: usize) -> Result<usize> {
    Ok(block_columns.min(crate::scalar::LANES * selected()?.march_lanes()))
}

/// Columns of the equal sub-blocks in which a block of `block_columns` is marched on the
/// selected path: the widest that divides the block, within [`march_columns`]. A block of 32
/// marches as 16 + 16 on AVX2, not 24 + 8: a row of one lane costs about 0.55 of a row of
/// three (`march_cycles`: 25.8 against 46.1–47.9 ns a row-step on a Zen 3 machine).
pub fn sub_block_columns(block_columns: usize) -> Result<usize> {
    Ok(widest_divisor(block_columns, march_columns(block_columns)?))
}

/// The widest whole number of lanes, at most `widest` columns, that divides `block_columns`.
fn widest_divisor(block_columns: usize, widest: usize) -> usize {
    let lanes = crate::scalar::LANES;
    (1..=widest / lanes)
        .rev()
        .map(|l| l * lanes)
        .find(|w| block_columns.is_multiple_of(*w))
        .unwrap_or(lanes)
}

/// The path the march runs on: `PEMTRACK_SIMD` if set, else [`SimdPath::best`]; decided once.
pub fn selected() -> Result<SimdPath> {
    SELECTED
        .get_or_init(|| match std::env::var("PEMTRACK_SIMD") {
            Ok(name) if !name.is_empty() => SimdPath::parse(&name),
            _ => Ok(SimdPath::best()),
        })
        .clone()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_generic_path_is_always_supported_and_names_round_trip() {
        assert!(SimdPath::Generic.supported());
        for p in SimdPath::ALL {
            assert_eq!(
                SimdPath::ALL.iter().find(|q| q.name() == p.name()),
                Some(&p)
            );
        }
        assert!(SimdPath::best().supported());
        assert!(SimdPath::parse("sse9").is_err());
    }

    #[test]
    fn a_block_is_cut_into_equal_sub_blocks_of_at_most_the_paths_width() {
        // AVX2's 24 columns: a block of 32 as 16 + 16, blocks of 16 and 8 whole
        assert_eq!(widest_divisor(32, 24), 16);
        assert_eq!(widest_divisor(16, 16), 16);
        assert_eq!(widest_divisor(8, 8), 8);
        // AVX-512's 32 and the generic path's 16
        assert_eq!(widest_divisor(32, 32), 32);
        assert_eq!(widest_divisor(32, 16), 16);
    }
}
