//! Butterworth filters, as `AnyFunButterworthFilter` applies them to motion-capture data (the
//! `Filter` of `AnyInputC3D`: by default second order, low pass at 10 Hz, forward and backward
//! for zero phase: Motion capture lesson 3, docs/mechanics.md §6, motion capture).
//!
//! The filter is the textbook digital Butterworth: the analog prototype's poles mapped by the
//! bilinear transform with the cutoff pre-warped, as a cascade of second-order sections (and
//! one first-order section for an odd order). Choices where AnyBody is silent (**I**):
//! - with the automatic initial condition, a forward-backward pass works as MATLAB's
//!   `filtfilt`: the signal is extended at each end by `3·N` samples of its odd reflection
//!   (`2·x₀ − xₖ`), each pass starts from the filter's steady state for its first sample, and
//!   the extension is cut off again. This reproduces the joint that lesson 4 of Motion capture
//!   identifies to 0.04 % (without the extension, the ends of the recording move it by 0.5 %);
//! - a single pass with the automatic initial condition starts from the steady state of the
//!   first sample (a constant signal passes unchanged), without extension.

use std::f64::consts::PI;

/// Which frequencies a filter keeps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pass {
    /// Below the cutoff.
    Low,
    /// Above the cutoff.
    High,
}

/// One section in transposed direct form II: `b` over `1 + a₁z⁻¹ + a₂z⁻²`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Section {
    b: [f64; 3],
    a: [f64; 2],
}

impl Section {
    /// The gain for a constant input.
    fn dc_gain(&self) -> f64 {
        (self.b[0] + self.b[1] + self.b[2]) / (1.0 + self.a[0] + self.a[1])
    }

    /// The state in which a constant input `x` gives a constant output.
    fn steady_state(&self, x: f64) -> [f64; 2] {
        let y = x * self.dc_gain();
        [y - self.b[0] * x, self.b[2] * x - self.a[1] * y]
    }

    fn run(&self, signal: &mut [f64], automatic_start: bool) {
        let Some(&first) = signal.first() else {
            return;
        };
        let mut z = if automatic_start {
            self.steady_state(first)
        } else {
            [0.0; 2]
        };
        for x in signal.iter_mut() {
            let input = *x;
            let y = self.b[0] * input + z[0];
            z[0] = self.b[1] * input - self.a[0] * y + z[1];
            z[1] = self.b[2] * input - self.a[1] * y;
            *x = y;
        }
    }
}

/// A digital Butterworth filter.
#[derive(Debug, Clone, PartialEq)]
pub struct Butterworth {
    sections: Vec<Section>,
}

impl Butterworth {
    /// The filter of order `order` with cutoff `cutoff` (Hz) for samples at `sampling` Hz.
    pub fn new(order: usize, cutoff: f64, sampling: f64, pass: Pass) -> Result<Self, String> {
        if order == 0 || order > 20 {
            return Err(format!("the order {order} is not between 1 and 20"));
        }
        if !(sampling.is_finite() && sampling > 0.0) {
            return Err(format!("the sampling frequency {sampling} is not positive"));
        }
        if !(cutoff > 0.0 && cutoff < sampling / 2.0) {
            return Err(format!(
                "the cutoff frequency {cutoff} Hz is not between 0 and half the sampling frequency ({} Hz)",
                sampling / 2.0
            ));
        }
        let k = (PI * cutoff / sampling).tan();
        let mut sections = Vec::with_capacity(order.div_ceil(2));
        for pair in 0..order / 2 {
            // The analog prototype's poles are exp(iπ(2k + N + 1) / 2N); a conjugate pair
            // gives a section with quality factor −1 / (2 Re p).
            let angle = PI * (2 * pair + order + 1) as f64 / (2 * order) as f64;
            let q = -1.0 / (2.0 * angle.cos());
            let norm = 1.0 / (1.0 + k / q + k * k);
            let a = [2.0 * (k * k - 1.0) * norm, (1.0 - k / q + k * k) * norm];
            let b = match pass {
                Pass::Low => {
                    let b0 = k * k * norm;
                    [b0, 2.0 * b0, b0]
                }
                Pass::High => [norm, -2.0 * norm, norm],
            };
            sections.push(Section { b, a });
        }
        if order % 2 == 1 {
            let norm = 1.0 / (1.0 + k);
            let b = match pass {
                Pass::Low => [k * norm, k * norm, 0.0],
                Pass::High => [norm, -norm, 0.0],
            };
            sections.push(Section {
                b,
                a: [(k - 1.0) * norm, 0.0],
            });
        }
        Ok(Butterworth { sections })
    }

    /// The filter's order.
    fn order(&self) -> usize {
        self.sections
            .iter()
            .map(|s| if s.b[2] == 0.0 && s.a[1] == 0.0 { 1 } else { 2 })
            .sum()
    }

    /// Filters `signal` in place, once forward, and then backward too when `zero_phase`
    /// (which squares the magnitude response and cancels the phase).
    pub fn apply(&self, signal: &mut [f64], zero_phase: bool, automatic_start: bool) {
        let pad = 3 * self.order();
        let n = signal.len();
        if zero_phase && automatic_start && n > pad {
            let mut extended = Vec::with_capacity(n + 2 * pad);
            extended.extend((1..=pad).rev().map(|k| 2.0 * signal[0] - signal[k]));
            extended.extend_from_slice(signal);
            extended.extend((1..=pad).map(|k| 2.0 * signal[n - 1] - signal[n - 1 - k]));
            self.forward_backward(&mut extended, true);
            signal.copy_from_slice(&extended[pad..pad + n]);
            return;
        }
        if zero_phase {
            self.forward_backward(signal, automatic_start);
        } else {
            for section in &self.sections {
                section.run(signal, automatic_start);
            }
        }
    }

    fn forward_backward(&self, signal: &mut [f64], automatic_start: bool) {
        for section in &self.sections {
            section.run(signal, automatic_start);
        }
        signal.reverse();
        for section in &self.sections {
            section.run(signal, automatic_start);
        }
        signal.reverse();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn second_order_coefficients_are_the_textbook_ones() {
        // butter(2, 0.2) (cutoff at a tenth of the sampling rate): b = [0.0675, 0.1349,
        // 0.0675], a = [1, -1.1430, 0.4128].
        let filter = Butterworth::new(2, 10.0, 100.0, Pass::Low).expect("valid");
        let [section] = filter.sections.as_slice() else {
            panic!("one section");
        };
        let close = |a: f64, b: f64| (a - b).abs() < 5e-5;
        assert!(close(section.b[0], 0.067455), "{section:?}");
        assert!(close(section.b[1], 0.134911));
        assert!(close(section.a[0], -1.142980));
        assert!(close(section.a[1], 0.412802));
    }

    /// The amplitude left of a sine of frequency `f` after the filter, in its middle.
    fn gain(filter: &Butterworth, f: f64, zero_phase: bool) -> f64 {
        let fs = 1000.0;
        let mut signal: Vec<f64> = (0..4000)
            .map(|k| (2.0 * PI * f * k as f64 / fs).sin())
            .collect();
        filter.apply(&mut signal, zero_phase, true);
        // Whole periods of every frequency tested: the amplitude from the mean square.
        let middle = &signal[1500..2500];
        (2.0 * middle.iter().map(|x| x * x).sum::<f64>() / middle.len() as f64).sqrt()
    }

    /// The bilinear Butterworth's magnitude: `1 / sqrt(1 + (tan(πf/fs) / tan(πfc/fs))^(±2N))`.
    fn exact(order: usize, f: f64, pass: Pass) -> f64 {
        let ratio = (PI * f / 1000.0).tan() / (PI * 50.0 / 1000.0).tan();
        let power = if pass == Pass::Low { 2.0 } else { -2.0 } * order as f64;
        1.0 / (1.0 + ratio.powf(power)).sqrt()
    }

    #[test]
    fn the_response_is_the_butterworth_one_with_minus_three_decibels_at_the_cutoff() {
        for order in [1, 2, 3, 4] {
            for pass in [Pass::Low, Pass::High] {
                let filter = Butterworth::new(order, 50.0, 1000.0, pass).expect("valid");
                let at_cutoff = gain(&filter, 50.0, false);
                assert!(
                    (at_cutoff - 0.5f64.sqrt()).abs() < 5e-3,
                    "{order} {pass:?}: {at_cutoff}"
                );
                for f in [2.0, 20.0, 50.0, 100.0, 400.0] {
                    let once = exact(order, f, pass);
                    // Forward and backward squares the magnitude.
                    let measured = gain(&filter, f, true);
                    assert!(
                        (measured - once * once).abs() < 5e-3 + 1e-2 * once * once,
                        "order {order} {pass:?} at {f} Hz: {measured} against {}",
                        once * once
                    );
                }
            }
        }
    }

    #[test]
    fn a_constant_signal_passes_unchanged_from_its_first_sample() {
        let filter = Butterworth::new(2, 3.0, 100.0, Pass::Low).expect("valid");
        let mut signal = vec![0.75; 50];
        filter.apply(&mut signal, true, true);
        assert!(signal.iter().all(|x| (x - 0.75).abs() < 1e-12));
        // Without the automatic start the filter rises from zero.
        let mut cold = vec![0.75; 50];
        filter.apply(&mut cold, false, false);
        assert!(cold[0] < 0.1);
    }

    #[test]
    fn the_extension_keeps_the_ends_of_a_ramp_closer() {
        // The odd reflection continues a straight line, so only the start transients, which
        // decay inside the extension, move the ends; the middle is the ramp exactly.
        let filter = Butterworth::new(2, 3.0, 100.0, Pass::Low).expect("valid");
        let original: Vec<f64> = (0..300).map(|k| 0.5 + 0.01 * k as f64).collect();
        let mut extended = original.clone();
        filter.apply(&mut extended, true, true);
        let mut bare = original.clone();
        filter.forward_backward(&mut bare, true);
        let error = |signal: &[f64], range: std::ops::Range<usize>| {
            range.fold(0.0f64, |m, k| m.max((signal[k] - original[k]).abs()))
        };
        let middle = error(&extended, 100..200);
        assert!(middle < 1e-6, "{middle}");
        for ends in [0..10, 290..300] {
            assert!(
                error(&extended, ends.clone()) < 0.5 * error(&bare, ends.clone()),
                "{} vs {}",
                error(&extended, ends.clone()),
                error(&bare, ends)
            );
        }
    }

    #[test]
    fn bad_settings_are_errors() {
        assert!(Butterworth::new(0, 3.0, 100.0, Pass::Low).is_err());
        assert!(Butterworth::new(2, 60.0, 100.0, Pass::Low).is_err());
        assert!(Butterworth::new(2, -1.0, 100.0, Pass::Low).is_err());
        assert!(Butterworth::new(2, 3.0, 0.0, Pass::Low).is_err());
    }
}
