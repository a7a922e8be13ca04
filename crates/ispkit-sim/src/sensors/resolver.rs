//! Angle sensors: a resolver (or an encoder) quantizing, offsetting and adding
//! noise to a gimbal angle.

use rand::Rng;
use serde::{Deserialize, Serialize};

use super::{check_part_documentation, deg_from_rad, join, normal, wrap_deg};
use crate::converter::{ConverterConfig, ConverterParams};
use crate::error::{SimError, check};

/// Settings of a gimbal's angle sensor: a resolver with its
/// resolver-to-digital converter, or an absolute optical encoder.
///
/// Static reading (deg), without a `converter`:
///
/// ```text
/// y = Q( W( theta / RAD_PER_DEG + offset_deg + noise_deg n ) )
/// ```
///
/// with `n` a standard normal draw, `W` the wrap into `(-180, 180]` (a
/// single-speed resolver is absolute within one turn) and `Q` rounding to the
/// nearest multiple of `360 / 2^bits` (the result stays in `(-180, 180]`).
/// The ideal resolver (the default) returns `theta / RAD_PER_DEG` exactly for
/// angles in `(-pi, pi]`.
///
/// # An absolute optical encoder
///
/// The static reading is also the model of a high-resolution absolute
/// optical ring encoder (the Renishaw RESOLUTE / Heidenhain RCN class: 26 to
/// 32 bits per turn, read serially over BiSS-C or EnDat 2.2 once per control
/// period): `bits` up to 32, no `converter`. The position word is latched at
/// the request, so the reading is the angle at the period start, quantized;
/// the encoder has no tracking loop and no velocity word (the relative rate
/// is estimated from the angle, `RateEstimatorParams`). Its interpolation
/// (sub-divisional) error, a periodic error of a few tens of nm on the
/// scale, is set as a white `noise_deg` when the gimbal moves over many
/// scale periods per control period, or as an `offset_deg` when it stays
/// within one; its installation eccentricity as `offset_deg`.
///
/// At 32 bits the step is `360 / 2^32 = 45 / 2^29` deg, a power-of-two
/// fraction of a small whole number: it, every count `k` up to `2^31` and
/// every reading `k 360 / 2^32` are exact in `f64` (`45 k < 2^37 < 2^53`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schemars", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields, default)]
pub struct ResolverParams {
    /// Resolution of the static reading, bits per turn: 0 = not quantized,
    /// else 8 to 32 (a resolver's converter: 10 to 16; an absolute optical
    /// encoder: 26 to 32). 0 with a converter.
    pub bits: u32,
    /// White angle noise, deg rms, 0 or more (added before quantization).
    pub noise_deg: f64,
    /// Constant offset (mounting/electrical zero error), deg.
    pub offset_deg: f64,
    /// The resolver's tracking converter (absent: the static reading above).
    /// With a converter, `bits` must be 0 (the converter's `speed_ratio` and
    /// `bits` set the resolution) and `noise_deg` is a white noise of the
    /// resolver, mechanical deg rms per converter sample, added in quadrature
    /// to the converter's `noise_lsb`.
    /// On the IAG and OAG it runs inside the plant integration and gives the
    /// angle word (and, with `kind = "converter"` rates, the velocity word);
    /// on the IEG and OEG only its angle word is modelled, settled on the
    /// angle at the period start: quantized to `360 / (n 2^bits)` with the
    /// loop-filtered front-end noise
    /// ([`crate::converter::ConverterConfig::settled_angle_noise`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub converter: Option<ConverterParams>,
    /// The part class the figures describe (the resolver and its converter,
    /// or the encoder), e.g. `"64X multi-speed resolver on a 16-bit tracking
    /// converter"`; documentation only (the simulation does not read it).
    /// Absent: not stated. When present: 1 to 1000 characters, no control
    /// characters.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub part_class: Option<String>,
    /// Where the figures come from (a data sheet and its table, the class's
    /// usual values, a physical argument); documentation only, as
    /// `part_class`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub source: Option<String>,
}

impl Default for ResolverParams {
    /// The ideal resolver.
    fn default() -> Self {
        ResolverParams {
            bits: 0,
            noise_deg: 0.0,
            offset_deg: 0.0,
            converter: None,
            part_class: None,
            source: None,
        }
    }
}

impl ResolverParams {
    /// Validates the settings of a resolver without a converter; errors name
    /// `prefix.field` (a converter needs the integration substep:
    /// [`ResolverParams::try_build_at`]).
    pub fn try_build(&self, prefix: &str) -> Result<ResolverConfig, SimError> {
        self.check_documentation(prefix)?;
        if self.converter.is_some() {
            return Err(SimError::invalid(
                join(prefix, "converter"),
                "a converter is built for an integration substep (try_build_at)".to_owned(),
            ));
        }
        self.try_build_static(prefix)
    }

    /// Validates the settings for integration substeps of `h` (s); errors
    /// name `prefix.field`.
    pub fn try_build_at(&self, prefix: &str, h: f64) -> Result<ResolverConfig, SimError> {
        self.check_documentation(prefix)?;
        let Some(conv) = &self.converter else {
            return self.try_build_static(prefix);
        };
        if self.bits != 0 {
            return Err(SimError::invalid(
                join(prefix, "bits"),
                format!(
                    "must be 0 with a converter (its `speed_ratio` and `bits` set the \
                     resolution), not {}",
                    self.bits
                ),
            ));
        }
        let (extra, offset) = self.check_noise_offset(prefix)?;
        let c = if extra > 0.0 {
            // The resolver's own noise, mechanical deg, in electrical LSB.
            let lsb = 360.0 / f64::from(1u32 << conv.bits.clamp(8, 24));
            let own = f64::from(conv.speed_ratio) * extra / lsb;
            let noise_lsb = check(
                &join(prefix, "converter.noise_lsb"),
                conv.noise_lsb,
                crate::converter::NOISE_LSB_RANGE,
            )?;
            ConverterParams {
                noise_lsb: noise_lsb.hypot(own),
                ..conv.clone()
            }
            .try_build(&join(prefix, "converter"), h)?
        } else {
            conv.try_build(&join(prefix, "converter"), h)?
        };
        let lsb = c.mechanical_lsb();
        Ok(ResolverConfig {
            lsb: Some(lsb),
            // 180 / lsb = n 2^(bits - 1), a whole number.
            half_counts: (180.0 / lsb).round(),
            noise_std: c.settled_angle_noise(),
            offset,
            converter: Some(c),
        })
    }

    /// `part_class` and `source`: absent, or one line of 1 to
    /// [`MAX_DOCUMENTATION_CHARS`] characters.
    fn check_documentation(&self, prefix: &str) -> Result<(), SimError> {
        check_part_documentation(prefix, self.part_class.as_deref(), self.source.as_deref())
    }

    /// `noise_deg` and `offset_deg` within their ranges, in that order.
    fn check_noise_offset(&self, prefix: &str) -> Result<(f64, f64), SimError> {
        let noise = check(
            &join(prefix, "noise_deg"),
            self.noise_deg,
            super::RESOLVER_NOISE_DEG_RANGE,
        )?;
        let offset = check(
            &join(prefix, "offset_deg"),
            self.offset_deg,
            super::RESOLVER_OFFSET_DEG_RANGE,
        )?;
        Ok((noise, offset))
    }

    fn try_build_static(&self, prefix: &str) -> Result<ResolverConfig, SimError> {
        // 2^bits as an f64, exact (a power of two) up to 2^32 and beyond.
        let steps = |b: u32| (1u64 << b) as f64;
        let lsb = match self.bits {
            0 => None,
            b @ 8..=32 => Some(360.0 / steps(b)),
            b => {
                return Err(SimError::invalid(
                    join(prefix, "bits"),
                    format!("{b} is not accepted: {}", super::RESOLVER_BITS_RULE),
                ));
            }
        };
        let (noise_std, offset) = self.check_noise_offset(prefix)?;
        Ok(ResolverConfig {
            lsb,
            half_counts: if self.bits == 0 {
                0.0
            } else {
                steps(self.bits - 1)
            },
            noise_std,
            offset,
            converter: None,
        })
    }
}

/// Validated resolver settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ResolverConfig {
    lsb: Option<f64>,
    half_counts: f64,
    noise_std: f64,
    offset: f64,
    converter: Option<ConverterConfig>,
}

impl ResolverConfig {
    /// The ideal resolver.
    pub const IDEAL: ResolverConfig = ResolverConfig {
        lsb: None,
        half_counts: 0.0,
        noise_std: 0.0,
        offset: 0.0,
        converter: None,
    };

    /// The tracking converter, if the resolver has one. [`Resolver::read`]
    /// then gives the settled angle word; the converter's dynamics are a
    /// [`crate::converter::Converter`].
    pub fn converter(&self) -> Option<&ConverterConfig> {
        self.converter.as_ref()
    }

    /// Quantization step of the angle reading, mechanical deg: `360 /
    /// 2^bits` (with a converter `360 / (n 2^bits)`); `None` when not
    /// quantized.
    pub fn lsb(&self) -> Option<f64> {
        self.lsb
    }

    /// Angle noise, deg rms.
    pub fn noise_std(&self) -> f64 {
        self.noise_std
    }

    /// Offset, deg.
    pub fn offset(&self) -> f64 {
        self.offset
    }
}

/// A resolver: settings and the last reading.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Resolver {
    config: ResolverConfig,
    last: f64,
}

impl Resolver {
    /// A resolver whose last reading is 0.
    pub fn new(config: ResolverConfig) -> Self {
        Resolver { config, last: 0.0 }
    }

    /// The reading of the true angle `angle_rad` (rad), deg in `(-180, 180]`.
    /// Draws one normal number when the noise is on.
    #[inline(always)]
    pub fn read<R: Rng + ?Sized>(&mut self, angle_rad: f64, rng: &mut R) -> f64 {
        let c = &self.config;
        let noise = if c.noise_std > 0.0 {
            c.noise_std * normal(rng)
        } else {
            0.0
        };
        let mut y = deg_from_rad(angle_rad);
        if c.offset != 0.0 {
            y += c.offset;
        }
        if c.noise_std > 0.0 {
            y += noise;
        }
        if !y.is_finite() {
            return self.last;
        }
        y = wrap_deg(y);
        if let Some(lsb) = c.lsb {
            // y / lsb is in (-half, half]; -half is the same angle as +half.
            let mut count = (y / lsb).round();
            if count <= -c.half_counts {
                count = c.half_counts;
            }
            y = count * lsb;
        }
        self.last = y;
        y
    }

    /// Forgets the last reading.
    pub fn reset(&mut self) {
        self.last = 0.0;
    }

    /// The last reading, deg.
    pub fn last(&self) -> f64 {
        self.last
    }

    /// The settings.
    pub fn config(&self) -> &ResolverConfig {
        &self.config
    }
}

// ---------------------------------------------------------------------------
// Relative-rate estimator
// ---------------------------------------------------------------------------

#[cfg(test)]
mod tests {
    use std::f64::consts::PI;

    use super::*;
    use crate::sensors::fixtures::*;

    // ---- resolver ---------------------------------------------------------

    #[test]
    fn resolver_quantizes_to_360_over_2_to_the_bits() {
        let cfg = ResolverParams {
            bits: 16,
            ..ResolverParams::default()
        }
        .try_build("r")
        .unwrap();
        let lsb = cfg.lsb().unwrap();
        assert_eq!(lsb.to_bits(), (360.0f64 / 65536.0).to_bits());
        assert!((lsb - 0.005_493_164_062_5).abs() < 1e-18);
        let mut s = Resolver::new(cfg);
        let mut r = rng(9);
        let mut worst = 0.0f64;
        let mut min_step = f64::INFINITY;
        let mut prev = f64::NAN;
        for i in 0..20_000 {
            let deg = -3.0 + i as f64 * 3.0e-4; // 0.3e-3 deg steps, 18 per LSB
            let y = s.read(deg * D2R, &mut r);
            let k = y / lsb;
            assert!((k - k.round()).abs() < 1e-9);
            worst = worst.max((y - deg).abs());
            let step = y - prev;
            if step > 0.0 {
                min_step = min_step.min(step);
                assert!((step - lsb).abs() < 1e-12, "jumped {step}");
            }
            prev = y;
        }
        assert!(worst <= lsb / 2.0 + 1e-12, "error {worst}");
        assert!(
            worst > 0.45 * lsb,
            "error {worst} never reached about LSB/2"
        );
        assert!((min_step - lsb).abs() < 1e-12);
        // Near ±180 the count wraps onto +180.
        let y = s.read(-PI + 1e-9, &mut r);
        assert_eq!(y.to_bits(), 180.0f64.to_bits());
    }

    #[test]
    fn resolver_noise_and_offset() {
        let cfg = ResolverParams {
            bits: 0,
            noise_deg: 0.01,
            offset_deg: 0.5,
            ..ResolverParams::default()
        }
        .try_build("r")
        .unwrap();
        let mut s = Resolver::new(cfg);
        let mut r = rng(10);
        let n = 50_000;
        let x: Vec<f64> = (0..n).map(|_| s.read(0.1, &mut r) - 0.1 / D2R).collect();
        let (m, sd) = mean_std(&x);
        assert!((m - 0.5).abs() < 5.0 * 0.01 / (n as f64).sqrt(), "mean {m}");
        assert!(
            (sd / 0.01 - 1.0).abs() < 5.0 / (2.0 * n as f64).sqrt(),
            "std {sd}"
        );
        // Non-finite angle: hold.
        let last = s.last();
        assert_eq!(s.read(f64::NAN, &mut r).to_bits(), last.to_bits());
    }

    #[test]
    fn resolver_validation() {
        for bits in [1, 7, 33, 64] {
            let e = ResolverParams {
                bits,
                ..ResolverParams::default()
            }
            .try_build("platform.resolvers.iag")
            .unwrap_err();
            assert!(
                e.to_string().starts_with("`platform.resolvers.iag.bits`"),
                "{e}"
            );
        }
        assert!(
            ResolverParams {
                bits: 24,
                ..ResolverParams::default()
            }
            .try_build("r")
            .unwrap()
            .lsb()
            .is_some_and(|l| (l * 16_777_216.0 - 360.0).abs() < 1e-12)
        );
        let e = ResolverParams {
            bits: 33,
            ..ResolverParams::default()
        }
        .try_build("r")
        .unwrap_err();
        assert_eq!(
            e.to_string(),
            "`r.bits`: 33 is not accepted: 0 (not quantized) or 8 to 32"
        );
        // With a converter `bits` stays 0, encoder resolutions included.
        for bits in [16, 26, 32] {
            let e = ResolverParams {
                bits,
                converter: Some(ConverterParams::default()),
                ..ResolverParams::default()
            }
            .try_build_at("sensors.iag_resolver", 1e-4)
            .unwrap_err();
            assert!(
                e.to_string()
                    .starts_with("`sensors.iag_resolver.bits`: must be 0 with a converter"),
                "{e}"
            );
        }
    }

    /// An absolute optical encoder of `bits` bits per turn (static reading).
    fn encoder(bits: u32) -> Resolver {
        Resolver::new(
            ResolverParams {
                bits,
                ..ResolverParams::default()
            }
            .try_build("sensors.iag_resolver")
            .unwrap(),
        )
    }

    #[test]
    fn encoder_steps_at_26_and_32_bits_by_hand() {
        // 360 / 2^26 = 45 / 2^23 deg = 5.364418029785156e-6 deg, i.e.
        // 2 pi / 2^26 rad = 93.63 nrad; 360 / 2^32 = 45 / 2^29 deg =
        // 8.381903171539307e-8 deg, i.e. 2 pi / 2^32 rad = 1.4629 nrad.
        let lsb26 = encoder(26).config().lsb().unwrap();
        assert_eq!(lsb26.to_bits(), (45.0f64 / 8_388_608.0).to_bits());
        assert!((lsb26 - 5.364_418_029_785_156e-6).abs() < 1e-21);
        assert!((lsb26 * D2R * 1e9 - 93.626_757_073_098_2).abs() < 1e-9);
        let lsb32 = encoder(32).config().lsb().unwrap();
        assert_eq!(lsb32.to_bits(), (45.0f64 / 536_870_912.0).to_bits());
        assert!((lsb32 - 8.381_903_171_539_307e-8).abs() < 1e-23);
        assert!((lsb32 * D2R * 1e9 - 1.462_918_079_267_159_7).abs() < 1e-12);
        // The ratio is 2^6 exactly.
        assert_eq!((lsb26 / lsb32).to_bits(), 64.0f64.to_bits());
    }

    #[test]
    fn encoder_quantization_is_exact_at_32_bits() {
        let mut s = encoder(32);
        let lsb = s.config().lsb().unwrap();
        let mut r = rng(12);
        // Over the whole turn: every reading is a whole count times the step,
        // exactly, and within half a step of the angle (the angle's own
        // representation in deg, an ulp of 180 = 2.8e-14 deg, is 3.4e-7 of a
        // step).
        let mut worst = 0.0f64;
        for i in 0..100_000 {
            let deg = -179.999 + i as f64 * 3.599_9e-3 + 1.234_567e-9;
            let y = s.read(deg * D2R, &mut r);
            let k = y / lsb;
            assert_eq!(k.to_bits(), k.round().to_bits(), "deg {deg}: {k} counts");
            assert!(k.abs() <= 2_147_483_648.0);
            assert_eq!((k * lsb).to_bits(), y.to_bits());
            worst = worst.max((y - deg).abs() / lsb);
        }
        assert!(worst <= 0.5 + 1e-6, "error {worst} steps");
        assert!(worst > 0.49, "error {worst} steps never reached about 1/2");
        // A slow sweep near 100 deg, a third of a step at a time: the reading
        // moves by exactly one step, never more, and never back.
        let (mut prev, mut moves) = (f64::NAN, 0);
        for i in 0..3000 {
            let deg = 100.0 + i as f64 * lsb / 3.0;
            let y = s.read(deg * D2R, &mut r);
            if i > 0 {
                let step = y - prev;
                assert!(
                    step.to_bits() == 0.0f64.to_bits() || step.to_bits() == lsb.to_bits(),
                    "step {step} at {i}"
                );
                moves += usize::from(step > 0.0);
            }
            prev = y;
        }
        assert!((999..=1000).contains(&moves), "{moves} steps in 1000 LSB");
        // The count at -180 is the one at +180: 2^31 steps, exactly 180 deg.
        let y = s.read(-PI + 1e-15, &mut r);
        assert_eq!(y.to_bits(), 180.0f64.to_bits());
        assert_eq!((2_147_483_648.0 * lsb).to_bits(), 180.0f64.to_bits());
        // No random number is drawn without noise.
        let mut fresh = rng(12);
        assert_eq!(r.next_u64(), fresh.next_u64());
    }
}
