//! An in-process slave for the algorithms' unit tests, after libcosim's `mock_slave`: an
//! integrator `x' = k*u` (output `y = x`, value reference 0; input `u`, value reference 1)
//! whose step with the input held is exact, `x <- x + k*u*h`, so a test can derive what every
//! algorithm must give. Like an FMU it checks its call sequence: each `fmi2DoStep` must start
//! at its own time, and after a discarded step only a restore is allowed (FMI's stepFailed).
//!
//! It has the other behaviours the master must handle too: a direct-feedthrough output
//! `z = u` ([`Z`], as PeltierPlant's current follows its voltage), a String input
//! ([`TEXT_IN`]) echoed by a direct-feedthrough String output ([`ECHO`]), and a String output
//! that changes at every step ([`LABEL`]: "name, step n", a comma inside for the CSV).

use fmi2_import::{FmuError, FmuFailure, StepOutcome, VariableType};

use crate::connections::{Layout, Probe, Route};
use crate::coupling::Coupling;
use crate::slave::{Batch, DiscardStatus, Slave, ValuesMut};

pub(crate) const Y: u32 = 0;
pub(crate) const U: u32 = 1;
pub(crate) const Z: u32 = 2;
pub(crate) const TEXT_IN: u32 = 3;
pub(crate) const ECHO: u32 = 4;
pub(crate) const LABEL: u32 = 5;

#[derive(Debug, Clone, Copy, PartialEq)]
struct State {
    time: f64,
    x: f64,
}

#[derive(Debug)]
pub(crate) struct MockSlave {
    name: String,
    k: f64,
    u: f64,
    text: String,
    steps: u64,
    now: State,
    saved: Option<State>,
    /// Steps longer than this are discarded (fmi2Discard).
    pub(crate) longest_step: f64,
    /// A step past this time is discarded after reaching it, and the mock says it
    /// terminated (fmi2Terminated, fmi2LastSuccessfulTime), as the Reference FMUs' Stair.
    pub(crate) ends_at: Option<f64>,
    step_failed: bool,
    /// fmi2GetReal fails once the mock's time is this or later (as tiny.c's
    /// GET_REAL_FAILS_FROM).
    pub(crate) reads_fail_from: Option<f64>,
    pub(crate) saves: u64,
    pub(crate) restores: u64,
    log: Vec<String>,
}

impl MockSlave {
    pub(crate) fn new(name: &str, k: f64, x0: f64, t0: f64) -> MockSlave {
        MockSlave {
            name: name.to_string(),
            k,
            u: 0.0,
            text: String::new(),
            steps: 0,
            now: State { time: t0, x: x0 },
            saved: None,
            longest_step: f64::INFINITY,
            ends_at: None,
            step_failed: false,
            reads_fail_from: None,
            saves: 0,
            restores: 0,
            log: Vec::new(),
        }
    }

    pub(crate) fn time(&self) -> f64 {
        self.now.time
    }

    fn refuse(&self, function: &'static str, detail: String) -> FmuError {
        FmuError::new(FmuFailure {
            fmu: "mock".into(),
            instance: self.name.clone(),
            function,
            status: None,
            raw_status: None,
            detail: Some(detail),
            last_log: self.log.clone(),
        })
    }
}

impl Slave for MockSlave {
    fn name(&self) -> &str {
        &self.name
    }

    fn set_values(&mut self, batch: &Batch) -> Result<(), FmuError> {
        self.set_reals(&batch.real_vrs, &batch.real)?;
        for (&vr, value) in batch.string_vrs.iter().zip(&batch.string) {
            match vr {
                TEXT_IN => self.text.clone_from(value),
                _ => return Err(self.refuse("fmi2SetString", format!("vr {vr} is no input"))),
            }
        }
        Ok(())
    }

    fn set_reals(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), FmuError> {
        if self.step_failed {
            return Err(self.refuse("fmi2SetReal", "in stepFailed".into()));
        }
        for (&vr, &value) in vrs.iter().zip(values) {
            match vr {
                U => self.u = value,
                _ => return Err(self.refuse("fmi2SetReal", format!("vr {vr} is no input"))),
            }
        }
        Ok(())
    }

    fn get_reals(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), FmuError> {
        if let Some(from) = self.reads_fail_from.filter(|&from| self.now.time >= from) {
            let detail = format!("fmi2GetReal fails from t = {from} on");
            return Err(self.refuse("fmi2GetReal", detail));
        }
        for (&vr, value) in vrs.iter().zip(values) {
            *value = match vr {
                Y => self.now.x,
                U | Z => self.u,
                _ => return Err(self.refuse("fmi2GetReal", format!("vr {vr} is unknown"))),
            };
        }
        Ok(())
    }

    fn get_values(&mut self, batch: ValuesMut<'_>) -> Result<(), FmuError> {
        self.get_reals(batch.real_vrs, batch.real)?;
        for (&vr, value) in batch.string_vrs.iter().zip(batch.string) {
            *value = match vr {
                TEXT_IN | ECHO => self.text.clone(),
                LABEL => format!("{}, step {}", self.name, self.steps),
                _ => return Err(self.refuse("fmi2GetString", format!("vr {vr} is unknown"))),
            };
        }
        Ok(())
    }

    fn do_step(&mut self, t: f64, h: f64, _no_prior: bool) -> Result<StepOutcome, FmuError> {
        if self.step_failed {
            return Err(self.refuse("fmi2DoStep", "in stepFailed".into()));
        }
        // As the Reference FMUs do, up to rounding: t0 + n*h from the master's counter and the
        // mock's running sum differ by ulps; a wrong rollback is off by whole steps.
        if (t - self.now.time).abs() > 1e-12 * t.abs().max(1.0) {
            let detail = format!("communication point {t}, expected {}", self.now.time);
            return Err(self.refuse("fmi2DoStep", detail));
        }
        if h > self.longest_step {
            self.step_failed = true;
            self.log.push(format!("a step of {h} s is too long"));
            return Ok(StepOutcome::Discarded);
        }
        if let Some(end) = self.ends_at.filter(|&end| t + h > end) {
            self.now = State {
                time: end,
                x: self.now.x + self.k * self.u * (end - t),
            };
            self.step_failed = true;
            return Ok(StepOutcome::Discarded);
        }
        self.now = State {
            time: t + h,
            x: self.now.x + self.k * self.u * h,
        };
        self.steps += 1;
        Ok(StepOutcome::Completed)
    }

    fn save_state(&mut self) -> Result<(), FmuError> {
        self.saves += 1;
        self.saved = Some(self.now);
        Ok(())
    }

    fn restore_state(&mut self) -> Result<(), FmuError> {
        self.restores += 1;
        if let Some(saved) = self.saved {
            self.now = saved;
            self.step_failed = false;
        }
        Ok(())
    }

    fn last_log(&self) -> Option<String> {
        self.log.last().cloned()
    }

    fn after_discard(&mut self) -> Result<DiscardStatus, FmuError> {
        Ok(DiscardStatus {
            terminated: self.ends_at.is_some(),
            last_successful_time: Some(self.now.time),
        })
    }
}

/// Two integrators in a loop, `a.u = b.y` and `b.u = a.y`, with both outputs observed and
/// coupled (the adaptive error norm covers both). With k_a = 1, k_b = -1 and x(0) = (1, 0)
/// this is the harmonic oscillator x_a' = x_b, x_b' = -x_a.
pub(crate) fn two_plants(a: MockSlave, b: MockSlave) -> (Coupling<'static, MockSlave>, Vec<Probe>) {
    let (mut layout, probes) = two_plants_layout();
    let order = crate::connections::gauss_seidel_order(2, &layout.edges);
    let coupling = Coupling::new(vec![a, b], &mut layout, None, order);
    (coupling, probes)
}

/// The buffers, routes and probes of [`two_plants`].
pub(crate) fn two_plants_layout() -> (Layout, Vec<Probe>) {
    let mut layout = Layout {
        outputs: vec![Batch::default(); 2],
        inputs: vec![Batch::default(); 2],
        observed: vec![Batch::default(); 2],
        routes: vec![Vec::new(); 2],
        external: vec![Vec::new(); 2],
        edges: vec![(1, 0), (0, 1)],
        coupled: vec![(0, 0), (1, 0)],
        probes: Vec::new(),
        columns: Vec::new(),
    };
    for (to, from) in [(0, 1), (1, 0)] {
        let from_index = layout.outputs[from].index(VariableType::Real, Y);
        let to_index = layout.inputs[to].index(VariableType::Real, U);
        layout.routes[to].push(Route {
            ty: VariableType::Real,
            transformation: None,
            from_slave: from,
            from_index,
            to_index,
        });
    }
    let probes = (0..2)
        .map(|slave| Probe {
            slave,
            ty: VariableType::Real,
            index: 0,
            coupled: true,
            feedthrough: false,
        })
        .collect();
    (layout, probes)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::algorithm::Steps;
    use crate::error::RunError;
    use crate::execution::step;
    use crate::observer::{MemoryObserver, Recorder};
    use crate::options::{Algorithm, Options};
    use crate::step_size;

    /// The harmonic oscillator of [`two_plants`]: a (k = 1) and b (k = -1) from x = (1, 0).
    fn oscillator() -> (MockSlave, MockSlave) {
        (
            MockSlave::new("a", 1.0, 1.0, 0.0),
            MockSlave::new("b", -1.0, 0.0, 0.0),
        )
    }

    fn options(stop: f64, step: f64, algorithm: Algorithm) -> Options {
        Options {
            start: 0.0,
            stop,
            step,
            algorithm,
            output_interval: None,
            variables: Vec::new(),
            fmu_logging: false,
        }
    }

    struct Run {
        result: Result<Steps, RunError>,
        rows: MemoryObserver,
        slaves: Vec<MockSlave>,
    }

    /// As `Execution` does after initialization: the initial exchange, then `step`.
    fn run(a: MockSlave, b: MockSlave, options: &Options) -> Run {
        let (mut coupling, probes) = two_plants(a, b);
        coupling.sweep(options.start).unwrap();
        let mut rows = MemoryObserver::default();
        let mut row = vec![0.0; probes.len()];
        let columns = ["a.y".to_string(), "b.y".to_string()];
        let mut recorder = Recorder::new(&mut rows, &probes, &mut row);
        let result = step(&mut coupling, &mut recorder, &columns, options);
        Run {
            result,
            rows,
            slaves: coupling.into_slaves(),
        }
    }

    /// The oscillator with more observed: a.z (direct feedthrough of a.u = b.y) and, along
    /// a String connection b.label -> a.text, b.label and a.echo (direct feedthrough of
    /// a.text). `feedthrough`: whether the probes of a.z and a.echo say so (the master's
    /// layout does from the model description); without, they are read as fmi2DoStep left
    /// them.
    fn with_feedthrough(feedthrough: bool) -> (Coupling<'static, MockSlave>, Vec<Probe>) {
        let (a, b) = oscillator();
        let (mut layout, mut probes) = two_plants_layout();
        let label = layout.outputs[1].index(VariableType::String, LABEL);
        let text = layout.inputs[0].index(VariableType::String, TEXT_IN);
        let z = layout.observed[0].index(VariableType::Real, Z);
        let echo = layout.observed[0].index(VariableType::String, ECHO);
        layout.routes[0].push(Route {
            ty: VariableType::String,
            transformation: None,
            from_slave: 1,
            from_index: label,
            to_index: text,
        });
        for (slave, ty, index, coupled, ft) in [
            (0, VariableType::Real, z, false, feedthrough),
            (1, VariableType::String, label, true, false),
            (0, VariableType::String, echo, false, feedthrough),
        ] {
            probes.push(Probe {
                slave,
                ty,
                index,
                coupled,
                feedthrough: ft,
            });
        }
        let order = crate::connections::gauss_seidel_order(2, &layout.edges);
        (Coupling::new(vec![a, b], &mut layout, None, order), probes)
    }

    fn run_with_feedthrough(feedthrough: bool, algorithm: Algorithm) -> MemoryObserver {
        let (mut coupling, probes) = with_feedthrough(feedthrough);
        let options = options(1.0, 0.1, algorithm);
        coupling.sweep(options.start).unwrap();
        let mut rows = MemoryObserver::default();
        let mut row = vec![0.0; probes.len()];
        let columns = ["a.y", "b.y", "a.z", "b.label", "a.echo"].map(String::from);
        let mut recorder = Recorder::new(&mut rows, &probes, &mut row);
        step(&mut coupling, &mut recorder, &columns, &options).unwrap();
        rows
    }

    // a.z = a.u = b.y and a.echo = a.text = b.label: read after the inputs of the row's time
    // are set, the row holds b's outputs of the same row, in both algorithms. Read as the
    // step left them, they are those of the row before (the inputs of the step's start).
    // Either way the coupled trajectory is the same: connections take the values after the
    // step (docs/master.md, "Direct feedthrough").
    #[test]
    fn direct_feedthrough_outputs_belong_to_the_time_of_their_row() {
        for algorithm in [Algorithm::Jacobi, Algorithm::GaussSeidel] {
            let now = run_with_feedthrough(true, algorithm);
            let lagging = run_with_feedthrough(false, algorithm);
            assert_eq!(now.times.len(), 11);
            for n in 0..now.times.len() {
                let (row, strings) = (&now.rows[n], &now.strings[n]);
                assert_eq!(row[2], row[1], "{algorithm:?} a.z at row {n}");
                assert_eq!(strings[0], format!("b, step {n}"));
                assert_eq!(strings[1], strings[0], "{algorithm:?} a.echo at row {n}");
                assert_eq!(row[..2], lagging.rows[n][..2], "{algorithm:?} row {n}");
                if n > 0 {
                    let before = &lagging.rows[n - 1];
                    assert_eq!(lagging.rows[n][2], before[1], "{algorithm:?} lagging a.z");
                    assert_eq!(lagging.strings[n][1], format!("b, step {}", n - 1));
                }
            }
            assert!(
                row_differs(&now, &lagging),
                "{algorithm:?}: the test saw no lag"
            );
        }
        // Adaptive: the inputs set for a row are set again by the next attempt, after the
        // state is saved, and restored states keep them; the trajectory is unchanged.
        let adaptive = Algorithm::Adaptive { tolerance: 1e-3 };
        let (now, lagging) = (
            run_with_feedthrough(true, adaptive),
            run_with_feedthrough(false, adaptive),
        );
        assert_eq!(now.times, lagging.times);
        assert!(now.times.len() > 11, "{} rows", now.times.len());
        for (row, before) in now.rows.iter().zip(&lagging.rows) {
            assert_eq!(row[2], row[1]);
            assert_eq!(row[..2], before[..2]);
        }
    }

    fn row_differs(a: &MemoryObserver, b: &MemoryObserver) -> bool {
        a.rows.iter().zip(&b.rows).any(|(x, y)| x[2] != y[2])
    }

    #[test]
    fn string_values_are_recorded_and_quoted_in_the_csv() {
        let rows = run_with_feedthrough(true, Algorithm::Jacobi);
        assert_eq!(rows.types[3], VariableType::String);
        assert_eq!(
            rows.string_column("b.label").unwrap()[3],
            "b, step 3".to_string()
        );
        assert_eq!(rows.string_column("a.y"), None);
        let mut csv = Vec::new();
        rows.write_csv(&mut csv).unwrap();
        let text = String::from_utf8(csv).unwrap();
        let line = text.lines().nth(4).unwrap();
        assert!(line.ends_with(",\"b, step 3\",\"b, step 3\""), "{line}");
        assert!(
            text.starts_with("time,a.y,b.y,a.z,b.label,a.echo\n"),
            "{text}"
        );
    }

    // A lone FMU that ends the simulation (fmi2Discard, then fmi2Terminated) gets a last row
    // at fmi2LastSuccessfulTime; in stepFailed no fmi2Set* is allowed (the mock refuses one),
    // so its direct-feedthrough output is read as the FMU has it.
    #[test]
    fn the_row_after_a_terminating_discard_sets_no_input() {
        let mut plant = MockSlave::new("p", 1.0, 0.0, 0.0);
        plant.ends_at = Some(0.25);
        let mut layout = Layout {
            outputs: vec![Batch::default()],
            inputs: vec![Batch::default()],
            observed: vec![Batch::default()],
            routes: vec![Vec::new()],
            external: vec![Vec::new()],
            edges: Vec::new(),
            coupled: Vec::new(),
            probes: Vec::new(),
            columns: Vec::new(),
        };
        let u = layout.inputs[0].index(VariableType::Real, U);
        layout.inputs[0].real[u] = 2.0;
        let z = layout.observed[0].index(VariableType::Real, Z);
        let y = layout.observed[0].index(VariableType::Real, Y);
        let probes: Vec<Probe> = [(z, true), (y, false)]
            .map(|(index, feedthrough)| Probe {
                slave: 0,
                ty: VariableType::Real,
                index,
                coupled: false,
                feedthrough,
            })
            .to_vec();
        let mut coupling = Coupling::new(vec![plant], &mut layout, None, vec![0]);
        let options = options(1.0, 0.1, Algorithm::Jacobi);
        coupling.sweep(0.0).unwrap();
        let mut rows = MemoryObserver::default();
        let mut row = vec![0.0; 2];
        let columns = ["p.z", "p.y"].map(String::from);
        let mut recorder = Recorder::new(&mut rows, &probes, &mut row);
        let steps = step(&mut coupling, &mut recorder, &columns, &options).unwrap();
        assert_eq!(steps.accepted, 2);
        assert_eq!(*rows.times.last().unwrap(), 0.25);
        // x = k u t = 2 t, exact in binary at these times.
        assert_eq!(rows.rows.last().unwrap(), &vec![2.0, 0.5]);
    }

    fn assert_close(actual: f64, expected: f64, bound: f64, what: &str) {
        assert!(
            (actual - expected).abs() <= bound,
            "{what}: {actual} != {expected} (bound {bound})"
        );
    }

    // Jacobi on the oscillator: both take the outputs at t_n, so with z = x_a + i x_b,
    // z_{n+1} = x_a + h x_b + i (x_b - h x_a) = (1 - i h) z_n, and from z_0 = 1
    // z_n = (1 - i h)^n = r^n e^{-i n theta}, r = sqrt(1 + h^2), theta = atan(h): explicit
    // Euler's spiral outwards. Bound: each step rounds each component a few times (a few
    // 2.2e-16 relative), 50 steps at |z| <= r^50 = 1.28 give under 1e-13, the closed form's
    // powi and cos a few ulps more.
    #[test]
    fn jacobi_on_two_plants_is_the_closed_form_spiral() {
        let h = 0.1;
        let (a, b) = oscillator();
        let run = run(a, b, &options(5.0, h, Algorithm::Jacobi));
        let steps = run.result.unwrap();
        assert_eq!((steps.accepted, steps.rejected), (50, 0));
        assert_eq!(run.rows.times.len(), 51);
        let (r, theta) = ((1.0 + h * h).sqrt(), h.atan());
        for (n, row) in run.rows.rows.iter().enumerate() {
            let (rn, angle) = (r.powi(n as i32), n as f64 * theta);
            assert_eq!(run.rows.times[n], n as f64 * h);
            assert_close(row[0], rn * angle.cos(), 1e-13, &format!("x_a at n = {n}"));
            assert_close(row[1], -rn * angle.sin(), 1e-13, &format!("x_b at n = {n}"));
        }
    }

    // Gauss–Seidel, a first (declaration order breaks the loop): x_a' = x_a + h x_b, then b
    // sees it: x_b' = x_b - h x_a'. The map M = [[1, h], [-h, 1 - h^2]] has det 1 and trace
    // 2 cos(phi) with cos(phi) = 1 - h^2/2 (symplectic Euler), so by Cayley–Hamilton
    // M^n = (sin(n phi) M - sin((n-1) phi) I) / sin(phi), and from (1, 0):
    // x_a,n = (sin(n phi) - sin((n-1) phi)) / sin(phi), x_b,n = -h sin(n phi) / sin(phi).
    // The amplitude stays bounded where Jacobi's grows. Bound as for Jacobi, with
    // 1/sin(phi) = 10 amplifying the closed form's rounding: 1e-12.
    #[test]
    fn gauss_seidel_on_two_plants_is_the_closed_form_rotation() {
        let h = 0.1;
        let (a, b) = oscillator();
        let run = run(a, b, &options(5.0, h, Algorithm::GaussSeidel));
        assert_eq!(run.result.unwrap().accepted, 50);
        let phi = (1.0 - h * h / 2.0).acos();
        for (n, row) in run.rows.rows.iter().enumerate() {
            let n = n as f64;
            let x_a = ((n * phi).sin() - ((n - 1.0) * phi).sin()) / phi.sin();
            let x_b = -h * (n * phi).sin() / phi.sin();
            assert_close(row[0], x_a, 1e-12, &format!("x_a at n = {n}"));
            assert_close(row[1], x_b, 1e-12, &format!("x_b at n = {n}"));
            assert!(row[0].hypot(row[1]) < 1.06, "bounded: {row:?}");
        }
    }

    /// Checks an adaptive run step by step: each accepted step H kept the two half steps,
    /// z_k = z_{k-1} (1 - i H/2)^2 (nothing of the whole step or of a rejected attempt
    /// remains), and passed the tolerance against the whole step z_{k-1} (1 - i H).
    fn assert_kept_the_half_steps(rows: &MemoryObserver, tolerance: f64, longest: f64) {
        for k in 1..rows.times.len() {
            let big = rows.times[k] - rows.times[k - 1];
            assert!(big > 0.0 && big <= longest, "step {k}: {big}");
            let (x_a, x_b) = (rows.rows[k - 1][0], rows.rows[k - 1][1]);
            let half = big / 2.0;
            let (a1, b1) = (x_a + half * x_b, x_b - half * x_a);
            let (a2, b2) = (a1 + half * b1, b1 - half * a1);
            assert_close(rows.rows[k][0], a2, 1e-15, &format!("x_a, step {k}"));
            assert_close(rows.rows[k][1], b2, 1e-15, &format!("x_b, step {k}"));
            let coarse = [x_a + big * x_b, x_b - big * x_a];
            let pairs = coarse.into_iter().zip(rows.rows[k].iter().copied());
            assert!(step_size::error_norm(pairs, tolerance) <= 1.0, "step {k}");
        }
    }

    // The whole-step/half-step difference is |z| H^2/4, so tolerance 1e-4 rejects
    // h_max = 0.5 (0.0625 against at most 1e-4 (1 + 1)) and settles near H = 0.02.
    #[test]
    fn adaptive_rolls_back_every_rejected_attempt_and_keeps_the_half_steps() {
        let tolerance = 1e-4;
        let (a, b) = oscillator();
        let run = run(a, b, &options(5.0, 0.5, Algorithm::Adaptive { tolerance }));
        let steps = run.result.unwrap();
        assert!(steps.rejected > 0, "{steps:?}");
        assert_eq!(steps.accepted as usize, run.rows.times.len() - 1);
        assert_eq!(*run.rows.times.last().unwrap(), 5.0);
        assert!(steps.largest < 0.05 && steps.smallest > 0.0, "{steps:?}");
        assert_kept_the_half_steps(&run.rows, tolerance, 0.5);
        for slave in &run.slaves {
            // One save per attempt; one restore between the whole step and its halves, one
            // more per rejection.
            assert_eq!(slave.saves, steps.accepted + steps.rejected);
            assert_eq!(slave.restores, steps.accepted + 2 * steps.rejected);
            assert_eq!(slave.time(), 5.0);
        }
    }

    #[test]
    fn adaptive_takes_a_discard_as_a_rejection_and_halves_the_step() {
        // b discards steps over 0.125: 0.5 and 0.25 are discarded first, and each growth
        // back to 0.25 after an easy step again. A tolerance of 1 rejects nothing else.
        let (a, mut b) = oscillator();
        b.longest_step = 0.125;
        let tolerance = 1.0;
        let run = run(a, b, &options(5.0, 0.5, Algorithm::Adaptive { tolerance }));
        let steps = run.result.unwrap();
        assert!(steps.rejected >= 2, "{steps:?}");
        assert_eq!(steps.largest, 0.125);
        assert_kept_the_half_steps(&run.rows, tolerance, 0.125);
        assert_eq!(run.slaves[1].time(), 5.0);
    }

    #[test]
    fn adaptive_gives_up_when_every_step_is_discarded() {
        let (a, mut b) = oscillator();
        b.longest_step = 0.0;
        let run = run(
            a,
            b,
            &options(1.0, 0.5, Algorithm::Adaptive { tolerance: 1e-3 }),
        );
        match run.result {
            Err(RunError::Step {
                time,
                message,
                rows,
            }) => {
                assert_eq!((time, rows), (0.0, 1));
                assert!(message.contains("an FMU discards every step"), "{message}");
            }
            other => panic!("{other:?}"),
        }
        // Every attempt was rolled back: 16 levels, the last one given up.
        assert_eq!(run.slaves[1].restores, u64::from(step_size::LEVELS));
        assert_eq!(run.slaves[0].time(), 0.0);
    }

    #[test]
    fn a_fixed_step_algorithm_stops_at_a_discard_naming_the_fmu_and_its_log() {
        for (algorithm, discarding) in [(Algorithm::Jacobi, 1), (Algorithm::GaussSeidel, 0)] {
            let (mut a, mut b) = oscillator();
            [&mut a, &mut b][discarding].longest_step = 0.05;
            let run = run(a, b, &options(1.0, 0.1, algorithm));
            let name = ["a", "b"][discarding];
            match run.result {
                Err(RunError::Step {
                    time,
                    message,
                    rows,
                }) => {
                    assert_eq!((time, rows), (0.0, 1), "{message}");
                    let expected = format!(
                        "component '{name}' discarded the step of 0.1 s (fmi2Discard); the fixed-step {} algorithm cannot shorten a step: use --algorithm adaptive or a smaller --step (its last log message: a step of 0.1 s is too long)",
                        algorithm.name()
                    );
                    assert_eq!(message, expected);
                }
                other => panic!("{other:?}"),
            }
            if algorithm == Algorithm::GaussSeidel {
                // b comes after the discarding a: it was not stepped.
                assert_eq!(run.slaves[1].time(), 0.0);
            }
        }
    }

    #[test]
    fn an_fmu_error_carries_the_rows_written_before_it() {
        // The mock refuses a step that starts at another time than its own: shift b's
        // clock, so that the step from t = 0 fails after the row at t0.
        let (a, mut b) = oscillator();
        b.now.time = 0.5;
        let run = run(a, b, &options(1.0, 0.1, Algorithm::Jacobi));
        match run.result {
            Err(RunError::Fmu {
                time,
                component,
                rows,
                ..
            }) => assert_eq!((time, component.as_str(), rows), (0.0, "b", 1)),
            other => panic!("{other:?}"),
        }
    }
}
