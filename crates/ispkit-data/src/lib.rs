//! The data both the simulator and identification stand on: column tables
//! read from and written to CSV ([`table`]), only from regular files ([`mod@file`]), or MATLAB MAT-files ([`mat`]), and the seeds and random
//! generators of a campaign ([`seed`]). Neither knows of the other's models.

pub mod file;
pub mod mat;
pub mod seed;
pub mod table;

pub use table::{Table, TableError};
