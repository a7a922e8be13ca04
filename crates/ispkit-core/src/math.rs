//! Elementary functions, unit conversions and the two-regressor
//! least-squares fit.
//!
//! With the `std` feature the platform's library is used; without it, `libm`
//! (a port of musl's, correctly rounded to within 1 ulp for the functions used
//! here). Both give the same results to within a few ulp.

/// Degrees per radian.
pub const DEG_PER_RAD: f64 = 180.0 / core::f64::consts::PI;
/// Radians per degree.
pub const RAD_PER_DEG: f64 = core::f64::consts::PI / 180.0;

/// Converts an angle or rate from degrees (deg, deg/s) to radians (rad, rad/s).
#[inline]
pub fn deg_to_rad(x: f64) -> f64 {
    x * RAD_PER_DEG
}

/// Converts an angle or rate from radians (rad, rad/s) to degrees (deg, deg/s).
#[inline]
pub fn rad_to_deg(x: f64) -> f64 {
    x * DEG_PER_RAD
}

macro_rules! unary {
    ($($(#[$m:meta])* $name:ident),*) => {$(
        $(#[$m])*
        #[inline]
        pub fn $name(x: f64) -> f64 {
            #[cfg(feature = "std")]
            { extern crate std; f64::$name(x) }
            #[cfg(not(feature = "std"))]
            { libm::$name(x) }
        }
    )*};
}

unary!(
    /// e^x.
    exp,
    /// Sine of `x` in radians.
    sin,
    /// Cosine of `x` in radians.
    cos,
    /// Tangent of `x` in radians.
    tan,
    /// Square root.
    sqrt
);

/// x^y.
#[inline]
pub fn powf(x: f64, y: f64) -> f64 {
    #[cfg(feature = "std")]
    {
        extern crate std;
        f64::powf(x, y)
    }
    #[cfg(not(feature = "std"))]
    {
        libm::pow(x, y)
    }
}

/// Sign with `signum0(0) = 0` (and `signum0(NaN) = 0`), as friction models need.
#[inline]
pub fn signum0(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// Clamps `x` to `[lo, hi]`; NaN maps to `lo.max(0.0).min(hi)`, a finite value.
#[inline]
pub fn clamp(x: f64, lo: f64, hi: f64) -> f64 {
    if x.is_nan() {
        0.0f64.max(lo).min(hi)
    } else {
        x.max(lo).min(hi)
    }
}

/// The normal equations of the least-squares fit of `y = a x1 + b x2`,
/// accumulated sample by sample:
///
/// ```text
/// [ sum x1 x1   sum x1 x2 ] [a]   [ sum x1 y ]
/// [ sum x1 x2   sum x2 x2 ] [b] = [ sum x2 y ]
/// ```
///
/// Allocation-free; [`NormalEquations2::solve`] gives `(a, b)` by Cramer's
/// rule.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct NormalEquations2 {
    s11: f64,
    s12: f64,
    s22: f64,
    r1: f64,
    r2: f64,
}

impl NormalEquations2 {
    /// No samples yet: every sum 0.
    pub const fn new() -> Self {
        NormalEquations2 {
            s11: 0.0,
            s12: 0.0,
            s22: 0.0,
            r1: 0.0,
            r2: 0.0,
        }
    }

    /// Adds the sample `y` with regressors `x1`, `x2` to the sums.
    #[inline]
    pub fn add(&mut self, x1: f64, x2: f64, y: f64) {
        self.s11 += x1 * x1;
        self.s12 += x1 * x2;
        self.s22 += x2 * x2;
        self.r1 += x1 * y;
        self.r2 += x2 * y;
    }

    /// The least-squares `(a, b)`: with `det = s11 s22 - s12^2`,
    /// `a = (r1 s22 - s12 r2) / det` and `b = (s11 r2 - s12 r1) / det`.
    ///
    /// A singular system (no samples, or `x1` and `x2` proportional) has
    /// `det = 0` and gives non-finite values.
    #[inline]
    pub fn solve(&self) -> (f64, f64) {
        let det = self.s11 * self.s22 - self.s12 * self.s12;
        let a = (self.r1 * self.s22 - self.s12 * self.r2) / det;
        let b = (self.s11 * self.r2 - self.s12 * self.r1) / det;
        (a, b)
    }
}

/// `2^y` without branches or calls, so that a loop over lanes of simulations
/// (`for l in 0..L { e[l] = exp2_branchless(y[l]) }`) vectorizes, and short
/// in latency for a single run.
///
/// Method: `2^y = 2^(n/256) 2^r` with `n = round(256 y)` (by the 1.5 2^44
/// shift, so no float-to-integer conversion), `|r| <= 1/512` exact,
/// `2^(n/256)` from a 256-entry table with the exponent added in integer
/// arithmetic, and `2^r - 1` by its degree-4 Taylor polynomial (truncation
/// below 3.8e-17).
///
/// Accuracy: within 1 ulp of the correctly rounded `2^y` for `-1022 <= y <
/// 1024 - 1/512` (tested against the platform's `exp2` and exact powers of
/// two; integers `y` give the power of two exactly). Outside: `y < -1022`
/// gives `+0` (the true value is subnormal, below 2.3e-308), `y >= 1024 -
/// 1/512` gives `+inf` (overflow is reported from 1.794e308, 0.14 % below the
/// largest finite double), `-inf` gives `+0`, `+inf` gives `+inf`, NaN gives
/// NaN.
#[inline(always)]
pub fn exp2_branchless(y: f64) -> f64 {
    const OVERFLOW: f64 = 1024.0 - 1.0 / 512.0;
    let e = exp2_in_range(y);
    // One select on the result (`|`, not `||`, keeps it one).
    let overflow = y >= OVERFLOW;
    let special = if overflow { f64::INFINITY } else { 0.0 };
    if (y < -1022.0) | overflow { special } else { e }
}

/// `2^y` for `y <= 0`, a decay factor in `[0, 1]` (a Stribeck curve's
/// exponential, a filter's pole): [`exp2_branchless`] without its overflow
/// check, which saves a third of its special-case work in a vectorized loop.
///
/// Accuracy: within 1 ulp of the correctly rounded `2^y` for `-1022 <= y <=
/// 0`; `y < -1022` and `-inf` give `+0`, NaN gives NaN. A positive `y` is
/// outside the contract: below `1024 - 1/512` it still gives `2^y` to 1 ulp,
/// above the result is unspecified (it never panics).
#[inline(always)]
pub fn exp2_decay(y: f64) -> f64 {
    let e = exp2_in_range(y);
    if y < -1022.0 { 0.0 } else { e }
}

/// `2^y` for `-1022 <= y < 1024 - 1/512`, unchecked (see [`exp2_branchless`]).
#[inline(always)]
fn exp2_in_range(y: f64) -> f64 {
    // 2^44 * 1.5: adding it rounds y to a multiple of 1/256, whose count n
    // sits in the low mantissa bits.
    const SHIFT: f64 = 26_388_279_066_624.0;
    const C1: f64 = core::f64::consts::LN_2;
    const C2: f64 = 0.24022650695910072;
    const C3: f64 = 0.05550410866482158;
    const C4: f64 = 0.009618129107628477;
    let kd = y + SHIFT;
    let bits = kd.to_bits();
    let r = y - (kd - SHIFT);
    // The table holds 2^(j/256) minus j << 44, so that adding n << 44 leaves
    // the exponent floor(n / 256) on top of it.
    let j = (bits & 255) as usize;
    let scale = f64::from_bits(EXP2_TABLE[j].wrapping_add(bits << 44));
    let r2 = r * r;
    let p = r * C1 + r2 * (C2 + r * C3) + (r2 * r2) * C4;
    scale + scale * p
}

/// `to_bits(2^(j/256)) - (j << 44)`, `j = 0..256`, each power correctly rounded.
#[rustfmt::skip]
const EXP2_TABLE: [u64; 256] = [
    0x3FF0000000000000, 0x3FEFFB1AFA5ABCBF, 0x3FEFF63DA9FB3335, 0x3FEFF168143B0281,
    0x3FEFEC9A3E778061, 0x3FEFE7D42E11BBCC, 0x3FEFE315E86E7F85, 0x3FEFDE5F72F654B1,
    0x3FEFD9B0D3158574, 0x3FEFD50A0E3C1F89, 0x3FEFD06B29DDF6DE, 0x3FEFCBD42B72A836,
    0x3FEFC74518759BC8, 0x3FEFC2BDF66607E0, 0x3FEFBE3ECAC6F383, 0x3FEFB9C79B1F3919,
    0x3FEFB5586CF9890F, 0x3FEFB0F145E46C85, 0x3FEFAC922B7247F7, 0x3FEFA83B23395DEC,
    0x3FEFA3EC32D3D1A2, 0x3FEF9FA55FDFA9C5, 0x3FEF9B66AFFED31B, 0x3FEF973028D7233E,
    0x3FEF9301D0125B51, 0x3FEF8EDBAB5E2AB6, 0x3FEF8ABDC06C31CC, 0x3FEF86A814F204AB,
    0x3FEF829AAEA92DE0, 0x3FEF7E95934F312E, 0x3FEF7A98C8A58E51, 0x3FEF76A45471C3C2,
    0x3FEF72B83C7D517B, 0x3FEF6ED48695BBC0, 0x3FEF6AF9388C8DEA, 0x3FEF672658375D2F,
    0x3FEF635BEB6FCB75, 0x3FEF5F99F8138A1C, 0x3FEF5BE084045CD4, 0x3FEF582F95281C6B,
    0x3FEF54873168B9AA, 0x3FEF50E75EB44027, 0x3FEF4D5022FCD91D, 0x3FEF49C18438CE4D,
    0x3FEF463B88628CD6, 0x3FEF42BE3578A819, 0x3FEF3F49917DDC96, 0x3FEF3BDDA27912D1,
    0x3FEF387A6E756238, 0x3FEF351FFB82140A, 0x3FEF31CE4FB2A63F, 0x3FEF2E85711ECE75,
    0x3FEF2B4565E27CDD, 0x3FEF280E341DDF29, 0x3FEF24DFE1F56381, 0x3FEF21BA7591BB70,
    0x3FEF1E9DF51FDEE1, 0x3FEF1B8A66D10F13, 0x3FEF187FD0DAD990, 0x3FEF157E39771B2F,
    0x3FEF1285A6E4030B, 0x3FEF0F961F641589, 0x3FEF0CAFA93E2F56, 0x3FEF09D24ABD886B,
    0x3FEF06FE0A31B715, 0x3FEF0432EDEEB2FD, 0x3FEF0170FC4CD831, 0x3FEEFEB83BA8EA32,
    0x3FEEFC08B26416FF, 0x3FEEF96266E3FA2D, 0x3FEEF6C55F929FF1, 0x3FEEF431A2DE883B,
    0x3FEEF1A7373AA9CB, 0x3FEEEF26231E754A, 0x3FEEECAE6D05D866, 0x3FEEEA401B7140EF,
    0x3FEEE7DB34E59FF7, 0x3FEEE57FBFEC6CF4, 0x3FEEE32DC313A8E5, 0x3FEEE0E544EDE173,
    0x3FEEDEA64C123422, 0x3FEEDC70DF1C5175, 0x3FEEDA4504AC801C, 0x3FEED822C367A024,
    0x3FEED60A21F72E2A, 0x3FEED3FB2709468A, 0x3FEED1F5D950A897, 0x3FEECFFA3F84B9D4,
    0x3FEECE086061892D, 0x3FEECC2042A7D232, 0x3FEECA41ED1D0057, 0x3FEEC86D668B3237,
    0x3FEEC6A2B5C13CD0, 0x3FEEC4E1E192AED2, 0x3FEEC32AF0D7D3DE, 0x3FEEC17DEA6DB7D7,
    0x3FEEBFDAD5362A27, 0x3FEEBE41B817C114, 0x3FEEBCB299FDDD0D, 0x3FEEBB2D81D8ABFF,
    0x3FEEB9B2769D2CA7, 0x3FEEB8417F4531EE, 0x3FEEB6DAA2CF6642, 0x3FEEB57DE83F4EEF,
    0x3FEEB42B569D4F82, 0x3FEEB2E2F4F6AD27, 0x3FEEB1A4CA5D920F, 0x3FEEB070DDE910D2,
    0x3FEEAF4736B527DA, 0x3FEEAE27DBE2C4CF, 0x3FEEAD12D497C7FD, 0x3FEEAC0827FF07CC,
    0x3FEEAB07DD485429, 0x3FEEAA11FBA87A03, 0x3FEEA9268A5946B7, 0x3FEEA84590998B93,
    0x3FEEA76F15AD2148, 0x3FEEA6A320DCEB71, 0x3FEEA5E1B976DC09, 0x3FEEA52AE6CDF6F4,
    0x3FEEA47EB03A5585, 0x3FEEA3DD1D1929FD, 0x3FEEA34634CCC320, 0x3FEEA2B9FEBC8FB7,
    0x3FEEA23882552225, 0x3FEEA1C1C70833F6, 0x3FEEA155D44CA973, 0x3FEEA0F4B19E9538,
    0x3FEEA09E667F3BCD, 0x3FEEA052FA75173E, 0x3FEEA012750BDABF, 0x3FEE9FDCDDD47645,
    0x3FEE9FB23C651A2F, 0x3FEE9F9298593AE5, 0x3FEE9F7DF9519484, 0x3FEE9F7466F42E87,
    0x3FEE9F75E8EC5F74, 0x3FEE9F8286EAD08A, 0x3FEE9F9A48A58174, 0x3FEE9FBD35D7CBFD,
    0x3FEE9FEB564267C9, 0x3FEEA024B1AB6E09, 0x3FEEA0694FDE5D3F, 0x3FEEA0B938AC1CF6,
    0x3FEEA11473EB0187, 0x3FEEA17B0976CFDB, 0x3FEEA1ED0130C132, 0x3FEEA26A62FF86F0,
    0x3FEEA2F336CF4E62, 0x3FEEA3878491C491, 0x3FEEA427543E1A12, 0x3FEEA4D2ADD106D9,
    0x3FEEA589994CCE13, 0x3FEEA64C1EB941F7, 0x3FEEA71A4623C7AD, 0x3FEEA7F4179F5B21,
    0x3FEEA8D99B4492ED, 0x3FEEA9CAD931A436, 0x3FEEAAC7D98A6699, 0x3FEEABD0A478580F,
    0x3FEEACE5422AA0DB, 0x3FEEAE05BAD61778, 0x3FEEAF3216B5448C, 0x3FEEB06A5E0866D9,
    0x3FEEB1AE99157736, 0x3FEEB2FED0282C8A, 0x3FEEB45B0B91FFC6, 0x3FEEB5C353AA2FE2,
    0x3FEEB737B0CDC5E5, 0x3FEEB8B82B5F98E5, 0x3FEEBA44CBC8520F, 0x3FEEBBDD9A7670B3,
    0x3FEEBD829FDE4E50, 0x3FEEBF33E47A22A2, 0x3FEEC0F170CA07BA, 0x3FEEC2BB4D53FE0D,
    0x3FEEC49182A3F090, 0x3FEEC674194BB8D5, 0x3FEEC86319E32323, 0x3FEECA5E8D07F29E,
    0x3FEECC667B5DE565, 0x3FEECE7AED8EB8BB, 0x3FEED09BEC4A2D33, 0x3FEED2C980460AD8,
    0x3FEED503B23E255D, 0x3FEED74A8AF46052, 0x3FEED99E1330B358, 0x3FEEDBFE53C12E59,
    0x3FEEDE6B5579FDBF, 0x3FEEE0E521356EBA, 0x3FEEE36BBFD3F37A, 0x3FEEE5FF3A3C2774,
    0x3FEEE89F995AD3AD, 0x3FEEEB4CE622F2FF, 0x3FEEEE07298DB666, 0x3FEEF0CE6C9A8952,
    0x3FEEF3A2B84F15FB, 0x3FEEF68415B749B1, 0x3FEEF9728DE5593A, 0x3FEEFC6E29F1C52A,
    0x3FEEFF76F2FB5E47, 0x3FEF028CF22749E4, 0x3FEF05B030A1064A, 0x3FEF08E0B79A6F1F,
    0x3FEF0C1E904BC1D2, 0x3FEF0F69C3F3A207, 0x3FEF12C25BD71E09, 0x3FEF16286141B33D,
    0x3FEF199BDD85529C, 0x3FEF1D1CD9FA652C, 0x3FEF20AB5FFFD07A, 0x3FEF244778FAFB22,
    0x3FEF27F12E57D14B, 0x3FEF2BA88988C933, 0x3FEF2F6D9406E7B5, 0x3FEF33405751C4DB,
    0x3FEF3720DCEF9069, 0x3FEF3B0F2E6D1675, 0x3FEF3F0B555DC3FA, 0x3FEF43155B5BAB74,
    0x3FEF472D4A07897C, 0x3FEF4B532B08C968, 0x3FEF4F87080D89F2, 0x3FEF53C8EACAA1D6,
    0x3FEF5818DCFBA487, 0x3FEF5C76E862E6D3, 0x3FEF60E316C98398, 0x3FEF655D71FF6075,
    0x3FEF69E603DB3285, 0x3FEF6E7CD63A8315, 0x3FEF7321F301B460, 0x3FEF77D5641C0658,
    0x3FEF7C97337B9B5F, 0x3FEF81676B197D17, 0x3FEF864614F5A129, 0x3FEF8B333B16EE12,
    0x3FEF902EE78B3FF6, 0x3FEF953924676D76, 0x3FEF9A51FBC74C83, 0x3FEF9F7977CDB740,
    0x3FEFA4AFA2A490DA, 0x3FEFA9F4867CCA6E, 0x3FEFAF482D8E67F1, 0x3FEFB4AAA2188510,
    0x3FEFBA1BEE615A27, 0x3FEFBF9C1CB6412A, 0x3FEFC52B376BBA97, 0x3FEFCAC948DD7274,
    0x3FEFD0765B6E4540, 0x3FEFD632798844F8, 0x3FEFDBFDAD9CBE14, 0x3FEFE1D802243C89,
    0x3FEFE7C1819E90D8, 0x3FEFEDBA3692D514, 0x3FEFF3C22B8F71F1, 0x3FEFF9D96B2A23D9,
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn conversions_round_trip() {
        assert!((rad_to_deg(core::f64::consts::PI) - 180.0).abs() < 1e-12);
        assert!((deg_to_rad(rad_to_deg(0.3)) - 0.3).abs() < 1e-15);
    }

    #[test]
    fn elementary_functions_against_known_values() {
        // (x, exp(x)) and friends, tolerance 2 ulp-ish on O(1) values.
        let table = [
            (0.0, 1.0),
            (1.0, core::f64::consts::E),
            (-2.0, 0.1353352832366127),
        ];
        for (x, y) in table {
            assert!((exp(x) - y).abs() <= 4e-16 * y.abs().max(1.0));
        }
        assert!((sin(core::f64::consts::FRAC_PI_6) - 0.5).abs() < 1e-15);
        assert!((cos(core::f64::consts::FRAC_PI_3) - 0.5).abs() < 1e-15);
        assert!((sqrt(2.0) - core::f64::consts::SQRT_2).abs() < 1e-15);
        assert!((powf(2.0, 0.5) - core::f64::consts::SQRT_2).abs() < 1e-15);
        assert!((tan(core::f64::consts::FRAC_PI_4) - 1.0).abs() < 1e-15);
    }

    /// Distance in ulps between two positive finite doubles.
    fn ulps(a: f64, b: f64) -> u64 {
        (a.to_bits() as i64 - b.to_bits() as i64).unsigned_abs()
    }

    #[test]
    fn exp2_branchless_is_exact_on_integers() {
        for k in -1022..=1023 {
            let y = f64::from(k);
            let exact = f64::from_bits(((k + 1023) as u64) << 52);
            assert_eq!(exp2_branchless(y).to_bits(), exact.to_bits(), "2^{k}");
        }
    }

    #[test]
    fn exp2_branchless_against_a_table() {
        // (y, 2^y correctly rounded), computed in 50-digit decimal arithmetic
        // from the exact binary value of y.
        let table = [
            (0.5, core::f64::consts::SQRT_2),
            (-0.5, core::f64::consts::FRAC_1_SQRT_2),
            (0.3333333333333333, 1.2599210498948732),
            (-10.25, 0.0008211879055212056),
            (core::f64::consts::LOG2_E, core::f64::consts::E),
            (-43.2808512266689, 9.357622968840185e-14),
            (1e-300, 1.0),
            (-1021.5, 3.1467296279827175e-308),
            (1023.5, 1.2711610061536464e308),
        ];
        for (y, v) in table {
            let e = exp2_branchless(y);
            assert!(ulps(e, v) <= 1, "2^{y}: {e:e} vs {v:e}");
        }
    }

    #[test]
    fn exp2_branchless_is_within_one_ulp_of_the_platform() {
        // A deterministic sweep: the full normal range, and the range of the
        // Stribeck exponent (-(w/ws)^2 log2 e) densely.
        let mut state = 0x9E37_79B9_7F4A_7C15u64;
        let mut uniform = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut worst = 0;
        for (lo, hi) in [
            (-1022.0, 1023.997),
            (-60.0, 0.0),
            (-1.0, 1.0),
            (-1e-3, 1e-3),
        ] {
            for _ in 0..200_000 {
                let y = lo + (hi - lo) * uniform();
                worst = worst.max(ulps(exp2_branchless(y), y.exp2()));
            }
        }
        assert!(worst <= 1, "{worst} ulp");
    }

    #[test]
    fn exp2_decay_is_exp2_branchless_on_its_domain() {
        let mut y = 0.0f64;
        while y > -1100.0 {
            assert_eq!(exp2_decay(y).to_bits(), exp2_branchless(y).to_bits(), "{y}");
            y -= 0.0123;
        }
        assert_eq!(exp2_decay(-0.0).to_bits(), 1.0f64.to_bits());
        assert_eq!(exp2_decay(f64::NEG_INFINITY).to_bits(), 0);
        assert_eq!(exp2_decay(-1e300).to_bits(), 0);
        assert!(exp2_decay(f64::NAN).is_nan());
        // Positive arguments below the overflow still give 2^y.
        assert_eq!(exp2_decay(10.5).to_bits(), exp2_branchless(10.5).to_bits());
    }

    #[test]
    fn exp2_branchless_special_values() {
        const INF: u64 = f64::INFINITY.to_bits();
        assert_eq!(exp2_branchless(0.0).to_bits(), 1.0f64.to_bits());
        assert_eq!(exp2_branchless(-0.0).to_bits(), 1.0f64.to_bits());
        assert!(exp2_branchless(f64::NAN).is_nan());
        assert_eq!(exp2_branchless(f64::NEG_INFINITY).to_bits(), 0);
        assert_eq!(exp2_branchless(-1022.000001).to_bits(), 0);
        assert_eq!(exp2_branchless(-1e300).to_bits(), 0);
        assert_eq!(exp2_branchless(f64::INFINITY).to_bits(), INF);
        assert_eq!(exp2_branchless(1024.0).to_bits(), INF);
        assert_eq!(exp2_branchless(1e300).to_bits(), INF);
        assert!(exp2_branchless(1023.997).is_finite());
        assert_eq!(exp2_branchless(1023.999).to_bits(), INF);
        assert!(exp2_branchless(-1022.0) > 0.0);
    }

    #[test]
    fn normal_equations_2_against_the_closed_form() {
        // y = 2 x1 - 3 x2 exactly: every sum, and so the solution, is exact.
        let mut ne = NormalEquations2::new();
        for (x1, x2) in [(1.0, 0.0), (0.0, 1.0), (1.0, 1.0), (2.0, -1.0)] {
            ne.add(x1, x2, 2.0 * x1 - 3.0 * x2);
        }
        let (a, b) = ne.solve();
        assert_eq!(
            (a.to_bits(), b.to_bits()),
            (2.0f64.to_bits(), (-3.0f64).to_bits())
        );

        // A noisy line y = a + b t (x1 = 1, x2 = t) against the textbook
        // slope `sum (t - mt)(y - my) / sum (t - mt)^2`, intercept `my - b mt`.
        let t = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0];
        let y = [0.9, 3.2, 4.8, 7.1, 9.0, 11.2];
        let mut ne = NormalEquations2::default();
        for (t, y) in t.iter().zip(y) {
            ne.add(1.0, *t, y);
        }
        let (a, b) = ne.solve();
        let mt = t.iter().sum::<f64>() / 6.0;
        let my = y.iter().sum::<f64>() / 6.0;
        let sty: f64 = t.iter().zip(y).map(|(t, y)| (t - mt) * (y - my)).sum();
        let stt: f64 = t.iter().map(|t| (t - mt) * (t - mt)).sum();
        let slope = sty / stt;
        assert!((b - slope).abs() < 1e-12, "{b} vs {slope}");
        assert!((a - (my - slope * mt)).abs() < 1e-12, "{a}");

        // Proportional regressors: det = 0, no finite solution.
        let mut ne = NormalEquations2::new();
        ne.add(1.0, 2.0, 1.0);
        ne.add(2.0, 4.0, 3.0);
        let (a, b) = ne.solve();
        assert!(!a.is_finite() && !b.is_finite());
        let (a, b) = NormalEquations2::new().solve();
        assert!(a.is_nan() && b.is_nan());
    }

    #[test]
    fn sign_and_clamp_are_total() {
        assert_eq!(signum0(0.0).to_bits(), 0.0f64.to_bits());
        assert_eq!(signum0(-0.0).to_bits(), 0.0f64.to_bits());
        assert_eq!(signum0(f64::NAN).to_bits(), 0.0f64.to_bits());
        assert_eq!(signum0(-3.0).to_bits(), (-1.0f64).to_bits());
        assert_eq!(clamp(f64::NAN, -1.0, 1.0).to_bits(), 0.0f64.to_bits());
        assert_eq!(clamp(f64::INFINITY, -1.0, 1.0).to_bits(), 1.0f64.to_bits());
        assert_eq!(clamp(f64::NAN, 2.0, 3.0).to_bits(), 2.0f64.to_bits());
    }
}
