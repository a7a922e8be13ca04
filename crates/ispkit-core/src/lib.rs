#![doc = include_str!("../README.md")]
#![cfg_attr(not(test), no_std)]
#![forbid(unsafe_code)]
#![cfg_attr(not(test), warn(missing_docs))]

/// Settings and choices as scenario files and the C interface read them:
/// `serde`'s (de)serialization and a `schemars` schema, each behind its
/// feature. Each item states its own `derive` list and `serde` container
/// attributes (`deny_unknown_fields`, `rename_all`, `default`); the
/// `without_schema` items have no schema.
macro_rules! serialized {
    (without_schema; $($item:item)*) => {
        $(
            #[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
            $item
        )*
    };
    ($($item:item)*) => {
        $(
            #[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
            #[cfg_attr(feature = "schemars", derive(schemars::JsonSchema))]
            $item
        )*
    };
}

/// The accessors of a block wrapper that owns a validated `config`, a
/// `Copy` `state` at rest when `Default`, and the `status` of the last
/// update: `reset`, `config` and `status`.
macro_rules! wrapper_accessors {
    ($config:ty, $reset_doc:literal, $config_doc:literal) => {
        #[doc = $reset_doc]
        pub fn reset(&mut self) {
            self.state = Default::default();
            self.status = $crate::status::Status::OK;
        }

        #[doc = $config_doc]
        pub fn config(&self) -> &$config {
            &self.config
        }

        /// Flags of the last update.
        pub fn status(&self) -> $crate::status::Status {
            self.status
        }
    };
}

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
