//! The accepted ranges of the timing every part of a scenario shares: the
//! control period and the plant's integration substeps (the scenario's
//! `[timing]`, and each sensor and the plant that run at its period).

use ispkit_core::Range;

/// Accepted `timing.ts`, s.
pub const TS_RANGE: Range = Range::POSITIVE;
/// Accepted `timing.substeps`.
pub const SUBSTEPS_RANGE: Range = Range::integers(1.0, 1000.0);
