#![doc = include_str!("../README.md")]
#![forbid(unsafe_code)]

pub mod conditioning;
pub mod error;
pub mod excitation;
pub mod first_order;
pub mod fit_report;
pub mod ident1;
pub mod identify;
pub mod least_squares;
pub mod optimize;
pub mod rigid_body;
pub mod signal;
pub mod uncertainty;
pub mod velocity_loop;

pub use error::IdentError;
pub use fit_report::FitReport;
