//! The paper's procedure as a library: what `ispkit reproduce` and `ispkit
//! calibrate` do, callable from tests, benchmarks and other front ends.
//!
//! *Discrete-Time Direct Model Reference Adaptive Control Application in a
//! High-Precision Inertially Stabilized Platform* runs, on its platform:
//!
//! 1. the identification of the velocity loop (Section II.A): the signal of
//!    Eq. (20) through the PI loop on a still carrier, the 24-parameter
//!    model fitted to the record ([`velocity_loop`]);
//! 2. the NFFCS built from that fit (never from the simulator's truth);
//! 3. the identification of the general controlled process PI + NFFCS +
//!    plant, Eq. (19) split by direction (Table I), at the MRAC's period,
//!    by the GA on the model's RMSE ([`general_process`]);
//! 4. the tracking simulation of Section III.D with the compensation halved
//!    (Fig. 4, isolation over one 6000 ms period; [`tracking`]);
//! 5. ten experiments for each controller (Tables II, III);
//! 6. the statistics of `s0` (Section IV.F).
//!
//! [`reproduction::reproduce`] runs them all on a platform and returns a
//! [`reproduction::Reproduction`] (every number, serializable) with the
//! [`reproduction::Runs`] its figures are drawn from; [`what_if`] changes one
//! thing on every row and runs all four again; [`calibration`] re-derives the
//! default platform's two calibrated values from the two figures they are
//! calibrated on. [`platform`] holds the default platform, built in.

pub mod calibration;
pub mod chain;
pub mod error;
pub mod general_process;
pub mod identifiability;
pub mod paper;
pub mod plan;
pub mod platform;
pub mod progress;
pub mod reproduction;
pub mod rigid_body;
pub mod sensor_study;
pub mod tracking;
pub mod velocity_loop;
pub mod what_if;

pub use error::PaperError;
pub use plan::Plan;
pub use progress::{Progress, Silent};
pub use reproduction::{Reproduction, Runs, reproduce};
