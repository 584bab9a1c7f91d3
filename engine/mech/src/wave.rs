//! Square waves of time (`AnyFunSquareWave`, `AnyFunSquareWaveThreshold`): values that switch
//! between levels with smooth transitions, as AnyMoCap weighs its markers (a marker that drops
//! out of the C3D file gets the weight 0 while it is missing).
//!
//! The engine's reading (docs/mechanics.md §1.5, **I**/**U** there):
//! - a transition of duration `dT` follows the smooth step `3x² − 2x³` of `x` from 0 to 1
//!   (continuous with its first derivative; the shape AnyBody uses is not documented);
//! - `AnyFunSquareWave`: before `Ts[0]` the values are `InitialValues`; from `Ts[j]` they move to
//!   column `j` of `Values` (one row per component), the transition starting at `Ts[j]`;
//! - `AnyFunSquareWaveThreshold`: a sample of `Data` is *high* when it is at least `Threshold`;
//!   the output of row `r` is `OutputValues[r][0]` while low and `OutputValues[r][1]` while high;
//!   the state changes at the first sample of a new state, and `TType = {rise, fall}` says
//!   whether each kind of change starts (`TransitionStart`) or ends (`TransitionEnd`) there, so
//!   that AMMR's `{TransitionStart, TransitionEnd}` has a marker's weight reach 0 by the first
//!   sample it is missing and rise only once it is back.
//!
//! Pure numbers: no model, no IO.

/// The smooth step from 0 to 1 over `x` in [0, 1], held outside.
fn smooth_step(x: f64) -> f64 {
    let x = x.clamp(0.0, 1.0);
    x * x * (3.0 - 2.0 * x)
}

/// How far a transition of `duration` beginning at `start` has gone at `t` (0 to 1); a
/// transition of no duration is a jump at `start`.
fn progress(t: f64, start: f64, duration: f64) -> f64 {
    if duration > 0.0 {
        smooth_step((t - start) / duration)
    } else if t >= start {
        1.0
    } else {
        0.0
    }
}

/// Where a transition sits against the time of its switch.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Transition {
    /// It begins at the switch (`TransitionStart`).
    Start,
    /// It is over at the switch (`TransitionEnd`).
    End,
}

impl Transition {
    /// `TransitionStart` or `TransitionEnd`.
    pub fn named(name: &str) -> Option<Self> {
        match name {
            "TransitionStart" => Some(Transition::Start),
            "TransitionEnd" => Some(Transition::End),
            _ => None,
        }
    }
}

/// `AnyFunSquareWave`: levels switched at given times.
#[derive(Debug, Clone, PartialEq)]
pub struct SquareWave {
    initial: Vec<f64>,
    /// Per switch: its time and the values after it, one per component.
    switches: Vec<(f64, Vec<f64>)>,
    duration: f64,
}

impl SquareWave {
    /// Checks the data: `values` has one row per component of `initial` and one column per
    /// switch time; the times do not decrease; `duration` is at least 0.
    pub fn new(
        initial: Vec<f64>,
        times: &[f64],
        values: &[Vec<f64>],
        duration: f64,
    ) -> Result<Self, String> {
        if values.len() != initial.len() {
            return Err(format!(
                "Values has {} rows for {} InitialValues",
                values.len(),
                initial.len()
            ));
        }
        if let Some(row) = values.iter().find(|row| row.len() != times.len()) {
            return Err(format!(
                "Values has rows of {} columns for {} switch times Ts",
                row.len(),
                times.len()
            ));
        }
        if times.windows(2).any(|w| w[1] < w[0]) || duration.is_nan() || duration < 0.0 {
            return Err("Ts must not decrease and dT must be at least 0".to_owned());
        }
        let switches = times
            .iter()
            .enumerate()
            .map(|(j, &t)| (t, values.iter().map(|row| row[j]).collect()))
            .collect();
        Ok(SquareWave {
            initial,
            switches,
            duration,
        })
    }

    /// The number of components.
    pub fn dimension(&self) -> usize {
        self.initial.len()
    }

    /// The values at `t`, one per component.
    pub fn at(&self, t: f64) -> Vec<f64> {
        let mut out = self.initial.clone();
        let mut before = self.initial.clone();
        for (start, after) in &self.switches {
            let share = progress(t, *start, self.duration);
            for ((value, from), to) in out.iter_mut().zip(&before).zip(after) {
                *value += share * (to - from);
            }
            before.clone_from(after);
        }
        out
    }
}

/// `AnyFunSquareWaveThreshold`: levels chosen by whether data sampled in time reach a
/// threshold.
#[derive(Debug, Clone, PartialEq)]
pub struct ThresholdWave {
    /// Per component: the value while low and the value while high.
    levels: Vec<(f64, f64)>,
    /// Per row of the data (one for all components, or one per component): whether the first
    /// sample is high, then the changes: their transition's start and +1 (rise) or −1 (fall).
    changes: Vec<(bool, Vec<(f64, f64)>)>,
    durations: (f64, f64),
}

impl ThresholdWave {
    /// Reads the samples `data` (one row, or one row per component) at `times` against
    /// `threshold`; `levels` per component; `rise` and `fall` the duration and placement of
    /// the two kinds of transition.
    pub fn new(
        times: &[f64],
        data: &[Vec<f64>],
        threshold: f64,
        levels: Vec<(f64, f64)>,
        rise: (f64, Transition),
        fall: (f64, Transition),
    ) -> Result<Self, String> {
        if data.is_empty() || (data.len() != 1 && data.len() != levels.len()) {
            return Err(format!(
                "Data has {} rows: one, or one per output ({})",
                data.len(),
                levels.len()
            ));
        }
        if let Some(row) = data
            .iter()
            .find(|row| row.len() != times.len() || row.is_empty())
        {
            return Err(format!(
                "Data has {} samples for {} times T",
                row.len(),
                times.len()
            ));
        }
        if !(rise.0 >= 0.0 && fall.0 >= 0.0) {
            return Err("dT must be at least 0".to_owned());
        }
        let start = |at: f64, (duration, placement): (f64, Transition)| match placement {
            Transition::Start => at,
            Transition::End => at - duration,
        };
        let changes = data
            .iter()
            .map(|row| {
                let high: Vec<bool> = row.iter().map(|x| *x >= threshold).collect();
                let changes = (1..high.len())
                    .filter(|&k| high[k] != high[k - 1])
                    .map(|k| {
                        if high[k] {
                            (start(times[k], rise), 1.0)
                        } else {
                            (start(times[k], fall), -1.0)
                        }
                    })
                    .collect();
                (high[0], changes)
            })
            .collect();
        Ok(ThresholdWave {
            levels,
            changes,
            durations: (rise.0, fall.0),
        })
    }

    /// The number of components.
    pub fn dimension(&self) -> usize {
        self.levels.len()
    }

    /// The values at `t`, one per component.
    pub fn at(&self, t: f64) -> Vec<f64> {
        let shares: Vec<f64> = self
            .changes
            .iter()
            .map(|(first_high, changes)| {
                let initial = if *first_high { 1.0 } else { 0.0 };
                let moved: f64 = changes
                    .iter()
                    .map(|&(start, sign)| {
                        let duration = if sign > 0.0 {
                            self.durations.0
                        } else {
                            self.durations.1
                        };
                        sign * progress(t, start, duration)
                    })
                    .sum();
                // Changes closer than their transitions overlap: the share stays a share.
                (initial + moved).clamp(0.0, 1.0)
            })
            .collect();
        self.levels
            .iter()
            .enumerate()
            .map(|(r, (low, high))| {
                let share = shares.get(r).copied().unwrap_or(shares[0]);
                low + share * (high - low)
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_square_wave_moves_smoothly_between_its_levels() {
        let wave = SquareWave::new(vec![0.0], &[1.0, 3.0], &[vec![2.0, 0.0]], 0.5).unwrap();
        assert_eq!(wave.at(0.0), vec![0.0]);
        assert!((wave.at(1.25)[0] - 1.0).abs() < 1e-12);
        assert_eq!(wave.at(2.0), vec![2.0]);
        assert!((wave.at(3.25)[0] - 1.0).abs() < 1e-12);
        assert_eq!(wave.at(4.0), vec![0.0]);
        assert!(SquareWave::new(vec![0.0], &[1.0], &[vec![1.0, 2.0]], 0.1).is_err());
    }

    #[test]
    fn a_dropped_marker_weighs_nothing_while_it_is_missing() {
        // Residuals −1 mark the missing samples 3 and 4 (t = 0.3, 0.4).
        let times: Vec<f64> = (0..8).map(|k| f64::from(k) / 10.0).collect();
        let residual = vec![vec![0.5, 0.5, 0.5, -1.0, -1.0, 0.5, 0.5, 0.5]];
        let wave = ThresholdWave::new(
            &times,
            &residual,
            0.0,
            vec![(0.0, 1.0), (0.0, 2.0)],
            (0.1, Transition::Start),
            (0.1, Transition::End),
        )
        .unwrap();
        assert_eq!(wave.at(0.0), vec![1.0, 2.0]);
        assert_eq!(wave.at(0.2), vec![1.0, 2.0]);
        assert!((wave.at(0.25)[0] - 0.5).abs() < 1e-12);
        assert_eq!(wave.at(0.3), vec![0.0, 0.0]);
        assert_eq!(wave.at(0.5), vec![0.0, 0.0]);
        assert!((wave.at(0.55)[1] - 1.0).abs() < 1e-12);
        assert_eq!(wave.at(0.6), vec![1.0, 2.0]);
    }

    #[test]
    fn bad_threshold_data_is_an_error() {
        let times = [0.0, 1.0];
        let levels = vec![(0.0, 1.0)];
        let both = (0.1, Transition::Start);
        assert!(ThresholdWave::new(&times, &[vec![1.0]], 0.0, levels.clone(), both, both).is_err());
        assert!(ThresholdWave::new(&times, &[], 0.0, levels, both, both).is_err());
    }
}
