#![doc = include_str!("../README.md")]
#![forbid(unsafe_code)]

pub mod error;
pub mod excitation;
pub mod filter;
pub mod first_order;
pub mod ident1;
pub mod identify;
pub mod least_squares;
pub mod optimize;
pub mod report;
pub mod rigid_body;
pub mod signal;
pub mod uncertainty;
pub mod velocity_loop;

pub use error::IdentError;
pub use report::FitReport;
