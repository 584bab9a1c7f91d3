//! `AnyMuscleModel3E`: the three-element Hill-type muscle (docs/mechanics.md §4.2).
//!
//! A contractile element (CE) and a parallel-elastic element (PE) side by side, in series with
//! an elastic tendon (T). No source states the equations (**U**); what is here is the
//! reference's reconstruction where it gives one, and a fit to the lesson charts where it
//! does not. Each choice is tagged and tested against the chart it was checked on
//! (`tests/mech_3e.rs`):
//!
//! * **Lengths** (C, Muscle modeling lesson 5, `Lm`, `Lt` and `PennationAngle` charts):
//!   `Lmt = Lm + Lt`, where `Lm` is the CE length along the line of action. The fibres keep
//!   their thickness `h = Lf0·sin Gamma0`, so the fibre length is `Lf = √(Lm² + h²)` and the
//!   pennation angle `γ = atan(h / Lm)` (0.655 → 0.287 rad on the chart, which `asin` or a
//!   fibre-length `Lm` do not give).
//! * **Tendon** (the reconstruction in docs/mechanics.md §4.2, checked: `Lt` 0.5140 at `Ft` 23.0 N and 0.5082
//!   at 8.9 N on the loaded charts): `Ft = F0·(exp(Jt·x) − 1)/(exp(Jt) − 1)` with
//!   `x = (Lt − Lt0)/(Lt0·Epsilon0)`, zero when slack.
//! * **Parallel element** (the reconstruction in docs/mechanics.md §4.2): zero until the fibre reaches `Lf0`
//!   (checked: the onset is at t ≈ 0.16 without load, 0.20 with it), then
//!   `Fp = F0·(exp(Jpe·u) − 1)/(exp(Jpe) − 1)` with `u = (Lf/Lf0 − 1)/(PEFactor − 1)`, so that
//!   an inactive fibre loaded with `F0` stretches to `PEFactor·Lf0` (T). It gives 4.26 N where
//!   the lesson's chart ends at 4.0 N, and the 0.63 N of the calibration lesson exactly.
//! * **Forces along the line** (C, the lesson's `Ft`, `Fm` and `Fp` charts agree with
//!   `Ft = Fm + Fp` to 0.1 N over the whole motion, and without load `Ft = Fp`): the
//!   pennation angle shapes the strength, not the sum.
//! * **Strength** (**I**, fitted): `F0·fl·fv·cos γ`, with
//!   `fl = exp(−(|Lf/Lf0 − 1.01| / 0.44)^1.75)` of the fibre length and the linear
//!   force–velocity factor of the two-element model, `fv = 1 + LmDot/Vmax` (at least 0),
//!   `Vmax = Lf0·(K1 + K2·Fcfast)` (T: the maximal speed grows with fibre length and the
//!   fast-fibre fraction). The uncorrected `Strength`, which the recruitment uses, is taken
//!   with the tendon at the strain `Epsilon0` it has when it carries `F0`, i.e. at full
//!   activity (C: only so does the correction move the activity the way the lesson's
//!   `CorrectedActivity` chart shows, down at the start where the fibres are short and up at
//!   the end where they are long; with a slack tendon it moves the other way at both ends).
//!   Fitted to the 21 points of the lesson's `Strength` chart: 3.5 % rms, 4.8 % at worst;
//!   Gaussian and parabolic curves in CE length, or without the cosine or the speed factor,
//!   leave 4–12 % rms.
//! * **Recruitment and correction** (T, lesson 5): the muscle is recruited with a passive
//!   force `Ft0` (the tendon force at zero activity, where the stretched tendon carries the
//!   parallel element, `Ft = Fp`) plus `activity × Strength`. The tendon force `Ft` so found
//!   stretches the tendon; the elements are then evaluated at that stretch, and
//!   `CorrectedActivity` is the CE force there over the strength there. The correction is
//!   local to the muscle (C: `Activity × Strength = Ft − Fp` on the lesson's charts).

/// The parameters of an `AnyMuscleModel3E`.
#[derive(Debug, Clone, PartialEq)]
pub struct ThreeElementLaw {
    /// Strength of the contractile element at optimal length, isometric (`F0`).
    pub f0: f64,
    /// Optimal fibre length (`Lf0`, old `Lfbar`).
    pub lf0: f64,
    /// Tendon slack length (`Lt0`); calibration sets it.
    pub lt0: f64,
    /// Pennation angle at optimal fibre length, radians (`Gamma0`, old `Gammabar`).
    pub gamma0: f64,
    /// Tendon strain at `F0` (`Epsilon0`, old `Epsilonbar`).
    pub epsilon0: f64,
    /// Tendon shape factor (`Jt`).
    pub jt: f64,
    /// Parallel-element shape factor (`Jpe`).
    pub jpe: f64,
    /// Fibre stretch, in `Lf0`, at which the inactive fibre carries `F0` (`PEFactor`).
    pub pe_factor: f64,
    /// Maximal fibre shortening speed, `Lf0·(K1 + K2·Fcfast)`.
    pub v_max: f64,
}

/// Centre, width and exponent of the fitted force–length curve (see the module's text).
const FORCE_LENGTH: (f64, f64, f64) = (1.01, 0.44, 1.75);

/// The elements of a three-element muscle at one state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThreeElementState {
    /// Contractile-element length along the line of action.
    pub lm: f64,
    /// Tendon length.
    pub lt: f64,
    /// Pennation angle.
    pub pennation: f64,
    /// Parallel-element force.
    pub fp: f64,
    /// Contractile-element force.
    pub fm: f64,
    /// Tendon force.
    pub ft: f64,
    /// The CE force over the CE strength at this length.
    pub activity: f64,
    /// Elastic energy in the tendon.
    pub tendon_energy: f64,
    /// Elastic energy in the parallel element.
    pub parallel_energy: f64,
}

impl ThreeElementLaw {
    fn thickness(&self) -> f64 {
        self.lf0 * self.gamma0.sin()
    }

    fn fibre(&self, lm: f64) -> (f64, f64) {
        let h = self.thickness();
        (lm.hypot(h), h.atan2(lm))
    }

    /// `(exp(j·x) − 1)/(exp(j) − 1)`, the normalized elastic curve, and its integral over
    /// `x`; linear when `j` is 0.
    fn elastic(j: f64, x: f64) -> (f64, f64) {
        if x <= 0.0 {
            return (0.0, 0.0);
        }
        if j.abs() < 1e-9 {
            return (x, x * x / 2.0);
        }
        let scale = j.exp_m1();
        ((j * x).exp_m1() / scale, ((j * x).exp_m1() / j - x) / scale)
    }

    /// The tendon's strain in units of `Epsilon0` at length `lt`.
    fn tendon_strain(&self, lt: f64) -> f64 {
        (lt - self.lt0) / (self.lt0 * self.epsilon0)
    }

    /// The fibre's stretch beyond `Lf0`, in units of `(PEFactor − 1)·Lf0`, at CE length `lm`.
    fn parallel_stretch(&self, lm: f64) -> f64 {
        let (fibre, _) = self.fibre(lm);
        (fibre / self.lf0 - 1.0) / (self.pe_factor - 1.0)
    }

    /// The tendon force at length `lt`.
    pub fn tendon_force(&self, lt: f64) -> f64 {
        self.f0 * Self::elastic(self.jt, self.tendon_strain(lt)).0
    }

    /// The tendon length that carries `ft` (the slack length for `ft ≤ 0`).
    pub fn tendon_length(&self, ft: f64) -> f64 {
        if ft <= 0.0 {
            return self.lt0;
        }
        let x = if self.jt.abs() < 1e-9 {
            ft / self.f0
        } else {
            (ft / self.f0 * self.jt.exp_m1()).ln_1p() / self.jt
        };
        self.lt0 * (1.0 + self.epsilon0 * x)
    }

    /// The parallel-element force at CE length `lm`.
    pub fn parallel_force(&self, lm: f64) -> f64 {
        self.f0 * Self::elastic(self.jpe, self.parallel_stretch(lm)).0
    }

    /// The strength along the line of action at CE length `lm` and lengthening speed
    /// `lm_dot`.
    fn strength_at(&self, lm: f64, lm_dot: f64) -> f64 {
        if lm <= 0.0 {
            return 0.0;
        }
        let (fibre, pennation) = self.fibre(lm);
        let (centre, width, exponent) = FORCE_LENGTH;
        let length = (-((fibre / self.lf0 - centre).abs() / width).powf(exponent)).exp();
        let speed = if self.v_max > 0.0 {
            (1.0 + lm_dot / self.v_max).max(0.0)
        } else {
            1.0
        };
        self.f0 * length * speed * pennation.cos()
    }

    /// The strength along the line of action with the tendon stretched as at full activity
    /// (the `Strength` output and the recruitment's column scale).
    pub fn strength(&self, lmt: f64, lmt_dot: f64) -> f64 {
        self.strength_at(lmt - self.lt0 * (1.0 + self.epsilon0), lmt_dot)
    }

    /// The tendon force at zero activity (`Ft0`): where the stretched tendon carries the
    /// parallel element's pull, `Ft = Fp`, found by bisection on the tendon force (the
    /// mismatch falls as the force grows, so the root is unique).
    pub fn passive_force(&self, lmt: f64) -> f64 {
        let mismatch = |ft: f64| {
            let lm = lmt - self.tendon_length(ft);
            if lm <= 0.0 {
                return -ft;
            }
            self.parallel_force(lm) - ft
        };
        if mismatch(0.0) <= 0.0 {
            return 0.0;
        }
        let (mut low, mut high) = (0.0, self.f0.max(1.0));
        while mismatch(high) > 0.0 && high < 1e12 {
            high *= 2.0;
        }
        for _ in 0..200 {
            let middle = 0.5 * (low + high);
            if mismatch(middle) > 0.0 {
                low = middle;
            } else {
                high = middle;
            }
            if high - low <= 1e-12 * high.max(1.0) {
                break;
            }
        }
        0.5 * (low + high)
    }

    /// The elements when the tendon carries `ft` at origin–insertion length `lmt` and rate
    /// `lmt_dot`: the one-time correction (the CE speed is taken as the unit's, **I**: the
    /// tendon's rate of stretch is not computed).
    pub fn corrected(&self, lmt: f64, lmt_dot: f64, ft: f64) -> ThreeElementState {
        let lt = self.tendon_length(ft);
        let lm = lmt - lt;
        let (_, pennation) = self.fibre(lm.max(0.0));
        let (parallel, parallel_integral) =
            Self::elastic(self.jpe, self.parallel_stretch(lm.max(0.0)));
        let fp = if lm > 0.0 { self.f0 * parallel } else { 0.0 };
        let fm = ft - fp;
        let strength = self.strength_at(lm, lmt_dot);
        let activity = if strength > 0.0 { fm / strength } else { 0.0 };
        let tendon_energy =
            self.f0 * self.lt0 * self.epsilon0 * Self::elastic(self.jt, self.tendon_strain(lt)).1;
        let parallel_energy = self.f0 * self.lf0 * (self.pe_factor - 1.0) * parallel_integral;
        ThreeElementState {
            lm,
            lt,
            pennation,
            fp,
            fm,
            ft,
            activity,
            tendon_energy,
            parallel_energy,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Muscle2 of the muscle-modeling lesson 5.
    fn lesson_muscle() -> ThreeElementLaw {
        ThreeElementLaw {
            f0: 100.0,
            lf0: 0.3,
            lt0: 0.5,
            gamma0: 30f64.to_radians(),
            epsilon0: 0.05,
            jt: 3.0,
            jpe: 3.0,
            pe_factor: 5.0,
            v_max: 0.3 * (2.0 + 8.0 * 0.4),
        }
    }

    #[test]
    fn tendon_length_inverts_tendon_force() {
        let law = lesson_muscle();
        for ft in [0.5, 10.0, 100.0, 400.0] {
            let lt = law.tendon_length(ft);
            assert!((law.tendon_force(lt) - ft).abs() < 1e-9 * ft.max(1.0));
        }
        assert_eq!(law.tendon_length(-3.0), law.lt0);
        // F0 at the strain Epsilon0.
        assert!((law.tendon_force(0.5 * 1.05) - 100.0).abs() < 1e-9);
    }

    #[test]
    fn parallel_element_starts_at_optimal_fibre_length_and_carries_f0_at_pe_factor() {
        let law = lesson_muscle();
        let onset = law.lf0 * law.gamma0.cos();
        assert_eq!(law.parallel_force(onset - 1e-6), 0.0);
        assert!(law.parallel_force(onset + 1e-3) > 0.0);
        let h = law.thickness();
        let stretched = ((5.0 * law.lf0).powi(2) - h * h).sqrt();
        assert!((law.parallel_force(stretched) - 100.0).abs() < 1e-9);
    }

    #[test]
    fn passive_force_balances_tendon_and_parallel_element() {
        let law = lesson_muscle();
        let ft = law.passive_force(1.0);
        let state = law.corrected(1.0, 0.0, ft);
        assert!(ft > 1.0);
        assert!((state.fp - ft).abs() < 1e-9);
        assert!(state.fm.abs() < 1e-6);
        assert_eq!(law.passive_force(0.7), 0.0);
    }

    #[test]
    fn correction_keeps_the_activity_of_a_rigid_tendon() {
        // A stiff tendon (tiny strain) leaves the corrected activity equal to the recruited
        // one.
        let mut law = lesson_muscle();
        law.epsilon0 = 1e-9;
        let (lmt, speed, activity) = (0.85, 0.2, 0.4);
        let ft = law.passive_force(lmt) + activity * law.strength(lmt, speed);
        let state = law.corrected(lmt, speed, ft);
        assert!((state.activity - activity).abs() < 1e-6, "{state:?}");
    }

    #[test]
    fn degenerate_lengths_give_zero_not_nan() {
        let law = lesson_muscle();
        assert_eq!(law.strength(0.2, 0.0), 0.0);
        let state = law.corrected(0.1, 0.0, 5.0);
        assert!(state.fm.is_finite() && state.activity.is_finite());
    }
}
