#![doc = include_str!("../README.md")]
#![cfg_attr(not(test), no_std)]
#![forbid(unsafe_code)]
#![cfg_attr(not(test), warn(missing_docs))]

pub mod error;
pub mod math;
pub mod status;

pub mod filter;
pub mod pi;

pub mod feedforward;
pub mod friction;

pub mod adaptive_law;
pub mod mrac;

pub mod kinematics;
pub mod observer;

pub mod isolation;

pub mod controller;
pub mod demo;
pub mod supervisor;

pub use error::{Error, Range};
pub use status::Status;
