#![doc = include_str!("../README.md")]

mod angle;
pub mod error;

pub mod campaign;
pub mod carrier;
pub mod converter;
pub mod environment;
pub mod experiment;
pub mod faults;
pub mod input;
pub mod model;
pub mod plant;
pub mod replay;
pub mod scenario;
pub mod sensors;
pub mod serde_nan;
pub mod sweep;
pub mod timing;

pub use error::SimError;
pub use ispkit_data::file;
pub use ispkit_data::table::{self, Table, TableError};
