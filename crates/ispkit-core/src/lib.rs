#![doc = include_str!("../README.md")]
#![cfg_attr(not(test), no_std)]
#![forbid(unsafe_code)]
#![cfg_attr(not(test), warn(missing_docs))]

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

/// The serialization policy of the settings types (the `*Params` structs,
/// the choices inside them and the friction model's half-planes and
/// sub-movements), applied as `#[apply(settings!)]`: with the `serde`
/// feature a settings type is (de)serialized and refuses unknown fields, with
/// `schemars` it has a JSON schema. A type's own serde options (`default`,
/// `rename_all`) stay at the type. It goes above the type's `#[derive]`, so
/// that derive helpers such as an enum's `#[default]` still resolve.
macro_rules! settings {
    ($($item:tt)*) => {
        #[cfg_attr(
            feature = "serde",
            derive(serde::Serialize, serde::Deserialize),
            serde(deny_unknown_fields)
        )]
        #[cfg_attr(feature = "schemars", derive(schemars::JsonSchema))]
        $($item)*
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
