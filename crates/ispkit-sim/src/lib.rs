//! Simulator of an inertially stabilized platform (ISP) and the data files
//! around it.
//!
//! This crate grows into the platform model (gimbal dynamics, friction truth,
//! sensors, carrier turbulence), the paper's three closed loops, scenarios and
//! campaigns. It already holds the CSV tables that logs and recorded signals
//! are read from and written to.

mod angle;
pub mod error;

pub mod campaign;
pub mod carrier;
pub mod converter;
pub mod environment;
pub mod experiment;
pub mod faults;
pub mod model;
pub mod plant;
pub mod scenario;
pub mod sensors;
pub mod serde_nan;

pub use error::SimError;
pub use ispkit_data::table::{self, Table, TableError};
