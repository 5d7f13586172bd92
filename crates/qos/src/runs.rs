//! Outage runs through a trial (docs/model.md §5, "QoS"): TS 22.104's
//! survival time is how long an application tolerates the service being
//! below its requirement before it fails.

/// What a trial's outage runs amount to, summed over its AGVs; several
/// trials' tallies add up ([`RunTally::add`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RunTally {
    /// AGV-sampling-times in all.
    pub samples: u64,
    /// AGV-sampling-times in outage.
    pub outage_samples: u64,
    /// Maximal runs of one AGV's consecutive outage sampling times.
    pub events: u64,
    /// The longest run, in sampling times.
    pub longest: u64,
    /// Runs whose length times the sampling time exceeds the survival time.
    pub beyond_survival: u64,
}

impl RunTally {
    /// The tally of two sets of trials together.
    pub fn add(&mut self, other: &RunTally) {
        self.samples += other.samples;
        self.outage_samples += other.outage_samples;
        self.events += other.events;
        self.longest = self.longest.max(other.longest);
        self.beyond_survival += other.beyond_survival;
    }
}

/// The outage runs of a trial's AGVs, fed one sampling time at a time.
#[derive(Clone, Debug)]
pub struct Runs {
    /// Per AGV, the sampling times a run of it may last before it is
    /// beyond the survival time: the largest count k with k·Δt not above
    /// the AGV's survival time.
    tolerated: Vec<u64>,
    current: Vec<u64>,
    tally: RunTally,
}

impl Runs {
    /// Runs of AGVs whose survival times are `survival_s` (one per AGV),
    /// sampled every `dt_s`. A run of k sampling times lasts k·Δt.
    pub fn new(survival_s: &[f64], dt_s: f64) -> Self {
        let tolerated = survival_s
            .iter()
            .map(|&s| {
                // k·Δt ≤ s, a relative 1e-9 above counting as on it, so that
                // 2 s at Δt = 0.1 s tolerates 20 sampling times.
                let k = (s / dt_s * (1.0 + 1e-9)).floor();
                if k.is_finite() && k >= 0.0 {
                    k as u64
                } else {
                    u64::MAX
                }
            })
            .collect::<Vec<_>>();
        Self {
            current: vec![0; tolerated.len()],
            tolerated,
            tally: RunTally::default(),
        }
    }

    /// One sampling time: `outage[i]` tells whether AGV i is in outage.
    ///
    /// # Panics
    /// If `outage` has another length than the AGVs: a programming error.
    pub fn step(&mut self, outage: &[bool]) {
        assert_eq!(outage.len(), self.current.len(), "one value per AGV");
        for (i, &out) in outage.iter().enumerate() {
            self.tally.samples += 1;
            if out {
                self.tally.outage_samples += 1;
                self.current[i] += 1;
            } else {
                self.close(i);
            }
        }
    }

    fn close(&mut self, i: usize) {
        let run = std::mem::take(&mut self.current[i]);
        if run > 0 {
            self.tally.events += 1;
            self.tally.longest = self.tally.longest.max(run);
            if run > self.tolerated[i] {
                self.tally.beyond_survival += 1;
            }
        }
    }

    /// The trial's tally: runs still open at its end end there.
    pub fn finish(mut self) -> RunTally {
        for i in 0..self.current.len() {
            self.close(i);
        }
        self.tally
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn runs_are_counted_and_measured() {
        // Two AGVs, Δt = 0.5 s; AGV 0 survives 1 s (2 sampling times), AGV 1
        // 0.4 s (0 sampling times: any outage is beyond it).
        let mut runs = Runs::new(&[1.0, 0.4], 0.5);
        let pattern = [
            [true, false],
            [true, true],
            [true, false],
            [false, false],
            [true, false],
        ];
        for p in pattern {
            runs.step(&p);
        }
        let t = runs.finish();
        assert_eq!(
            t,
            RunTally {
                samples: 10,
                outage_samples: 5,
                // AGV 0: a run of 3 and a run of 1 (open at the end); AGV 1: 1.
                events: 3,
                longest: 3,
                // 3 x 0.5 s > 1 s; AGV 1's 0.5 s > 0.4 s.
                beyond_survival: 2,
            }
        );
    }

    #[test]
    fn a_run_as_long_as_the_survival_time_survives() {
        let mut runs = Runs::new(&[2.0], 0.1);
        for _ in 0..20 {
            runs.step(&[true]);
        }
        assert_eq!(runs.clone().finish().beyond_survival, 0);
        runs.step(&[true]);
        assert_eq!(runs.finish().beyond_survival, 1);
    }
}
