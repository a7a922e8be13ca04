//! A recorded carrier rate: linear interpolation between the samples of a
//! CSV file, held or repeated past its end.

/// A recorded rate, rad/s, on strictly increasing sample times.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Recorded {
    pub(super) times: Vec<f64>,
    pub(super) values: Vec<f64>,
    /// Slope of each interval, rad/s².
    pub(super) slopes: Vec<f64>,
    /// Trapezoid integral from the first sample to each sample, rad.
    pub(super) cumulative: Vec<f64>,
    pub(super) repeat: bool,
    /// Time shift added to `t` before the lookup, s.
    pub(super) shift: f64,
    /// Antiderivative at `shift`, rad, so that the angle is 0 at `t = 0`.
    pub(super) integral_at_shift: f64,
}

impl Recorded {
    pub(super) fn first(&self) -> f64 {
        self.times.first().copied().unwrap_or(0.0)
    }
    pub(super) fn last(&self) -> f64 {
        self.times.last().copied().unwrap_or(0.0)
    }
    pub(super) fn duration(&self) -> f64 {
        self.last() - self.first()
    }

    /// For `repeat`, `(cycles, t mapped into [first, last))`; else `(0, t)`.
    #[inline]
    pub(super) fn wrap(&self, t: f64) -> (f64, f64) {
        if !self.repeat {
            return (0.0, t);
        }
        let p = self.duration();
        let x = t - self.first();
        let mut k = (x / p).floor();
        let mut r = x - k * p;
        if r < 0.0 {
            r += p;
            k -= 1.0;
        } else if r >= p {
            r -= p;
            k += 1.0;
        }
        (k, self.first() + r)
    }

    /// Interval index `i` with `times[i] <= t < times[i + 1]`, for `first <= t < last`.
    #[inline]
    pub(super) fn search(&self, t: f64) -> usize {
        let n = self.times.len();
        self.times
            .partition_point(|&x| x <= t)
            .saturating_sub(1)
            .min(n.saturating_sub(2))
    }

    #[inline]
    pub(super) fn in_interval(&self, i: usize, t: f64) -> f64 {
        self.values[i] + self.slopes[i] * (t - self.times[i])
    }

    /// The value at an already shifted and wrapped time, with a cursor hint.
    #[inline]
    pub(super) fn value_at(&self, t: f64, cursor: &mut usize) -> f64 {
        if t < self.first() {
            return self.values.first().copied().unwrap_or(0.0);
        }
        if t >= self.last() {
            return self.values.last().copied().unwrap_or(0.0);
        }
        let mut i = *cursor;
        if i < self.times.len().saturating_sub(1) && self.times[i] <= t {
            // Here t < last, so this stops before i + 1 reaches the last sample.
            while self.times[i + 1] <= t {
                i += 1;
            }
        } else {
            i = self.search(t);
        }
        *cursor = i;
        self.in_interval(i, t)
    }

    #[inline]
    pub(super) fn rate(&self, t: f64) -> f64 {
        let (_, tw) = self.wrap(t + self.shift);
        let mut cursor = usize::MAX;
        self.value_at(tw, &mut cursor)
    }

    /// Antiderivative with value 0 at the first sample.
    pub(super) fn antiderivative(&self, u: f64) -> f64 {
        let (k, u) = self.wrap(u);
        let total = self.cumulative.last().copied().unwrap_or(0.0);
        let inner = if u < self.first() {
            self.values.first().copied().unwrap_or(0.0) * (u - self.first())
        } else if u >= self.last() {
            total + self.values.last().copied().unwrap_or(0.0) * (u - self.last())
        } else {
            let i = self.search(u);
            self.cumulative[i]
                + 0.5 * (u - self.times[i]) * (self.values[i] + self.in_interval(i, u))
        };
        k * total + inner
    }

    pub(super) fn set_shift(&mut self, shift: f64) {
        self.shift = shift;
        self.integral_at_shift = self.antiderivative(shift);
    }
}

#[cfg(test)]
mod tests {
    use std::f64::consts::PI;
    use std::path::{Path, PathBuf};

    use crate::carrier::fixtures::*;
    use crate::carrier::{Profile, ProfileParams};
    use crate::error::SimError;

    const REC: &str = "time,rate\n0,0\n1,10\n3,-10\n4,0\n";

    /// The record above, by hand, in deg/s.
    pub(super) fn rec_deg(t: f64) -> f64 {
        if t <= 0.0 {
            0.0
        } else if t < 1.0 {
            10.0 * t
        } else if t < 3.0 {
            10.0 - 10.0 * (t - 1.0)
        } else if t < 4.0 {
            -10.0 + 10.0 * (t - 3.0)
        } else {
            0.0
        }
    }

    #[test]
    pub(super) fn recorded_interpolates_and_holds() {
        let p = recorded(REC, false).unwrap();
        for k in -20..60 {
            let t = f64::from(k) * 0.1;
            assert!(close(p.rate(t), rec_deg(t) * D2R, 1e-14), "t = {t}");
        }
        let h = recorded("time,rate\n1,5\n2,7\n", false).unwrap();
        assert!(close(h.rate(-3.0), 5.0 * D2R, 1e-16));
        assert!(close(h.rate(9.0), 7.0 * D2R, 1e-16));
        // Angle: triangles 5 (0..2) and -5 (2..4) deg; held 0 after.
        assert!(close(p.angle(1.0), 5.0 * D2R, 1e-14));
        assert!(close(p.angle(2.0), 10.0 * D2R, 1e-14));
        assert!(close(p.angle(2.5), (10.0 - 1.25) * D2R, 1e-14));
        assert!(close(p.angle(10.0), 0.0, 1e-14));
        // Held values integrate linearly, also before the record.
        assert!(close(h.angle(0.5), 5.0 * 0.5 * D2R, 1e-15));
        assert!(close(h.angle(3.0), (5.0 + 6.0 + 7.0) * D2R, 1e-14));
        // Scale.
        let s = Profile::from_table(
            &table(REC),
            Path::new("x"),
            "time",
            "rate",
            -2.0,
            false,
            "k",
        )
        .unwrap();
        assert!(close(s.rate(0.5), -10.0 * D2R, 1e-15));
        assert!(close(s.rate_bound(), 20.0 * D2R, 1e-15));
    }

    #[test]
    pub(super) fn recorded_repeats() {
        let p = recorded(REC, true).unwrap();
        for k in -100..200 {
            let t = f64::from(k) * 0.1 + 0.01;
            let r = rec_deg(t.rem_euclid(4.0)) * D2R;
            assert!(close(p.rate(t), r, 1e-13), "t = {t}");
        }
        // One period integrates to 0: the angle is periodic.
        assert!(close(p.angle(41.0), p.angle(1.0), 1e-12));
        assert!(close(p.angle(-3.0), p.angle(1.0), 1e-12));
        // A record whose mean is not 0 accumulates an angle per period.
        let q = recorded("time,rate\n0,1\n2,1\n", true).unwrap();
        assert!(close(q.angle(7.0), 7.0 * D2R, 1e-13));
    }

    #[test]
    pub(super) fn recorded_fill_stages_equal_rate_bit_for_bit() {
        let mut text = String::from("time,rate\n");
        for i in 0..400 {
            let t = f64::from(i) * 0.0137 + 0.2 * (f64::from(i) * 0.9).sin().abs() * 0.01;
            text.push_str(&format!("{t},{}\n", (t * 3.0).sin() * 7.0));
        }
        for repeat in [false, true] {
            let p = recorded(&text, repeat).unwrap().with_time_shift(0.3);
            let mut out = [0.0; 21];
            for k in 0..7000 {
                let t0 = f64::from(k) * 1e-3 - 0.5;
                p.fill_stages(t0, 5e-5, &mut out);
                for (j, v) in out.iter().enumerate() {
                    assert_eq!(v.to_bits(), p.rate(t0 + j as f64 * 5e-5).to_bits());
                }
            }
        }
    }

    #[test]
    pub(super) fn recorded_time_shift_and_phase() {
        let p = recorded(REC, true).unwrap();
        // Phase pi = half the 4 s record = 2 s.
        let s = p.with_phase_offset(PI);
        for k in 0..50 {
            let t = f64::from(k) * 0.13;
            assert!(close(s.rate(t), p.rate(t + 2.0), 1e-14));
            assert!(close(s.angle(t), p.angle(t + 2.0) - p.angle(2.0), 1e-13));
        }
        assert!(close(s.angle(0.0), 0.0, 1e-16));
    }

    #[test]
    pub(super) fn recorded_errors_name_file_row_and_key() {
        let e = recorded("time,rate\n0,0\n1,1\n1,2\n", false)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("`carrier.yaw.time_column`")
                && e.contains("turb.csv, row 3")
                && e.contains("row 2"),
            "{e}"
        );
        let e = recorded("time,rate\n0,0\n2,1\n1,2\n", false)
            .unwrap_err()
            .to_string();
        assert!(e.contains("row 3"), "{e}");
        let e = recorded("time,rate\n0,0\nNaN,1\n", false)
            .unwrap_err()
            .to_string();
        assert!(e.contains("turb.csv, row 2") && e.contains("finite"), "{e}");
        let e = recorded("time,rate\n0,0\n1,inf\n", false)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("`carrier.yaw.rate_column`") && e.contains("row 2"),
            "{e}"
        );
        let e = recorded("time,rate\n0,0\n", false).unwrap_err().to_string();
        assert!(e.contains("at least 2 rows"), "{e}");
        let e = Profile::from_table(
            &table(REC),
            Path::new("turb.csv"),
            "t",
            "rate",
            1.0,
            false,
            "c",
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("missing column `t`"), "{e}");
    }

    /// A turntable log `file` of columns `s` (time) and `w` (rate), played
    /// once at `scale`.
    fn log_profile(file: &str, scale: f64) -> ProfileParams {
        ProfileParams::Recorded {
            file: PathBuf::from(file),
            time_column: "s".into(),
            rate_column: "w".into(),
            scale,
            repeat: false,
        }
    }

    #[test]
    pub(super) fn recorded_file_is_read_relative_to_the_base_dir() {
        let dir = std::env::temp_dir().join(format!("ispkit-carrier-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("turb.csv"), "# turntable log\ns,w\n0,0\n2,4\n").unwrap();
        let params = log_profile("turb.csv", 0.5);
        let p = params.try_build("carrier.yaw", &dir).unwrap();
        assert!(close(p.rate(1.0), 1.0 * D2R, 1e-16));
        // A bad record in a file names the file and row.
        std::fs::write(dir.join("bad.csv"), "s,w\n0,0\n0,4\n").unwrap();
        let bad = log_profile("bad.csv", 1.0);
        let e = bad.try_build("carrier.yaw", &dir).unwrap_err().to_string();
        assert!(e.contains("bad.csv, row 2"), "{e}");
        let missing = log_profile("nope.csv", 1.0);
        assert!(matches!(
            missing.try_build("c", &dir),
            Err(SimError::Table(_))
        ));
        std::fs::remove_dir_all(&dir).unwrap();
        let empty = log_profile("", 1.0);
        let e = empty
            .try_build("carrier.yaw", Path::new("."))
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("`carrier.yaw.file`"), "{e}");
    }
}
