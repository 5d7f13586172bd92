//! `qosnav._qosnav`: the extension module under the Python package
//! (docs/model.md §7, "The Python package"). Every call runs the code the
//! command line runs (the façade's `World`, `planning::plan`,
//! `simulate::run_in_memory`) and hands back what the command would print
//! or write: JSON text for the package to parse, numpy arrays for maps and
//! traces. Errors become the package's exception classes
//! (`qosnav/_errors.py`) with the command line's one-line message. Long
//! calls release the GIL; a simulation checks for Ctrl-C every 20 ms and
//! stops at the next trial. The module installs no signal handler.

use nav_core::RadioMap;
use numpy::{PyArray1, PyArrayMethods};
use pyo3::exceptions::{PyFileNotFoundError, PyKeyboardInterrupt};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyType};
use qosnav::experiment::RunArgs;
use qosnav::simulate::{self, TraceLine};
use qosnav::{Coordination, Error, GlobalKind, Method, Scenario, World, planning};
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Duration;

/// How often a running simulation looks for Ctrl-C and reports progress.
const POLL: Duration = Duration::from_millis(20);

/// The package's exception for a qosnav error: scenario and world errors
/// are `ScenarioError` (also a `ValueError`), a bad argument `UsageError`
/// (also a `ValueError`), a planner's refusal `PlanError`, the simulator's
/// `SimulationError`, anything else `QosnavError`, each with the command
/// line's message; a stop on request is `KeyboardInterrupt`.
fn raise(py: Python<'_>, e: &Error) -> PyErr {
    let class = match e {
        Error::Interrupted => return PyKeyboardInterrupt::new_err("simulation interrupted"),
        Error::Scenario(_) | Error::World(_) => "ScenarioError",
        Error::Usage(_) => "UsageError",
        Error::Plan(_) | Error::AllPlansFailed(_) => "PlanError",
        Error::Sim(_) => "SimulationError",
        _ => "QosnavError",
    };
    let message = e.to_string();
    let found = py
        .import("qosnav._errors")
        .and_then(|m| m.getattr(class))
        .and_then(|c| c.cast_into::<PyType>().map_err(PyErr::from));
    match found {
        Ok(class) => PyErr::from_type(class, message),
        Err(import) => import,
    }
}

/// A usage error of the package's own, named by its argument.
fn usage(py: Python<'_>, message: String) -> PyErr {
    raise(py, &Error::Usage(message))
}

/// A scenario made concrete, as `qosnav validate` checks it.
#[pyclass(frozen, name = "World", module = "qosnav._qosnav")]
struct PyWorld {
    world: Arc<World>,
}

impl PyWorld {
    fn build(py: Python<'_>, make: impl FnOnce() -> Result<World, Error> + Send) -> PyResult<Self> {
        let world = py.detach(make).map_err(|e| raise(py, &e))?;
        Ok(Self {
            world: Arc::new(world),
        })
    }
}

#[pymethods]
impl PyWorld {
    /// The world of the scenario file at `path`.
    #[staticmethod]
    fn from_file(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        if !path.exists() {
            return Err(PyFileNotFoundError::new_err((
                2,
                "No such file or directory",
                path.display().to_string(),
            )));
        }
        Self::build(py, || Ok(World::new(Scenario::load(&path)?)?))
    }

    /// The world of a scenario given as JSON text; relative paths in it
    /// are taken from the current directory.
    #[staticmethod]
    fn from_json(py: Python<'_>, text: String) -> PyResult<Self> {
        Self::build(py, move || Ok(World::new(Scenario::from_json(&text)?)?))
    }

    /// The validated scenario as JSON text, every default spelt out.
    fn scenario_json(&self) -> String {
        self.world.scenario().to_json_pretty()
    }

    /// This world with `radio.import` the `.npy` file whose bytes are
    /// `npy`: what the scenario would read from such a file.
    #[pyo3(signature = (npy, center_m, size_m, cell_size_m, quantity, tx))]
    // The arguments of the Python method, one for one.
    #[allow(clippy::too_many_arguments)]
    fn with_radio_array(
        &self,
        py: Python<'_>,
        npy: Vec<u8>,
        center_m: [f64; 2],
        size_m: [f64; 2],
        cell_size_m: [f64; 2],
        quantity: String,
        tx: Option<Vec<u64>>,
    ) -> PyResult<Self> {
        let tx = match tx.as_deref() {
            None => serde_json::Value::Null,
            Some([one]) => (*one).into(),
            Some(each) => each.to_vec().into(),
        };
        let import = serde_json::json!({
            "format": "npy",
            "path": "(array in memory)",
            "quantity": quantity,
            "tx": tx,
            "center_m": center_m,
            "size_m": size_m,
            "cell_size_m": cell_size_m,
        });
        let import: scenario::Import =
            serde_json::from_value(import).map_err(|e| usage(py, format!("quantity: {e}")))?;
        let mut s = self.world.scenario().clone();
        s.radio.import = Some(import);
        let bytes: Arc<[u8]> = npy.into();
        Self::build(py, move || Ok(World::with_radio_array(s, bytes)?))
    }

    /// Trial `trial`'s radio map of a run seeded `seed`, as `qosnav
    /// radio-map` writes it: per cell, in arrays of shape (ny, nx) whose row
    /// index grows with +y.
    #[pyo3(signature = (seed = 0, trial = 0, shadowing = true))]
    fn radio_map<'py>(
        &self,
        py: Python<'py>,
        seed: u64,
        trial: u64,
        shadowing: bool,
    ) -> PyResult<Bound<'py, PyDict>> {
        let world = &self.world;
        let map = py
            .detach(|| world.radio_map(seed, trial, shadowing))
            .map_err(|e| raise(py, &e.into()))?;
        let g = world.geometry();
        let (nx, ny) = (g.nx() as usize, g.ny() as usize);
        let grid = |v: &[f64]| PyArray1::from_slice(py, v).reshape([ny, nx]);
        let out = PyDict::new(py);
        out.set_item("snr_db", grid(map.snr_db_cells())?)?;
        out.set_item("se_bps_hz", grid(map.se_cells())?)?;
        lattice(py, world, &out)?;
        // As `radio-map`: the column exists with several stations only.
        if map.network().links().len() > 1 {
            let serving = map.serving_cells();
            out.set_item(
                "serving_bs",
                PyArray1::from_slice(py, serving).reshape([ny, nx])?,
            )?;
        }
        Ok(out)
    }

    /// `qosnav estimate`: the kriging estimate of trial `trial`'s map from
    /// the scenario's `radio.estimate` measurements (with `online`, what the
    /// proposed method's fleet learned by the trial's end), as numpy arrays
    /// of shape (ny, nx) (docs/model.md §1, "Maps learned from
    /// measurements").
    #[pyo3(signature = (seed = 0, trial = 0))]
    fn estimate<'py>(
        &self,
        py: Python<'py>,
        seed: u64,
        trial: u64,
    ) -> PyResult<Bound<'py, PyDict>> {
        let world = &self.world;
        let estimate = py
            .detach(|| qosnav::experiment::estimate(world, seed, trial))
            .map_err(|e| raise(py, &e))?
            .estimate;
        let g = world.geometry();
        let (nx, ny) = (g.nx() as usize, g.ny() as usize);
        let grid = |v: &[f64]| PyArray1::from_slice(py, v).reshape([ny, nx]);
        let out = PyDict::new(py);
        out.set_item("snr_db", grid(&estimate.snr_db)?)?;
        out.set_item(
            "snr_std_db",
            grid(estimate.std_db.as_deref().unwrap_or_default())?,
        )?;
        let se: Vec<f64> = estimate
            .snr_db
            .iter()
            .map(|&s| nav_core::se_from_snr_db(s))
            .collect();
        out.set_item("se_bps_hz", grid(&se)?)?;
        lattice(py, world, &out)?;
        Ok(out)
    }

    /// `qosnav plan` of one task: its JSON text.
    #[pyo3(signature = (planner, start, goal, seed = 0, trial = 0, slack = None))]
    #[allow(clippy::too_many_arguments)]
    fn plan(
        &self,
        py: Python<'_>,
        planner: &str,
        start: (f64, f64),
        goal: (f64, f64),
        seed: u64,
        trial: u64,
        slack: Option<f64>,
    ) -> PyResult<String> {
        let kind = GlobalKind::by_name(planner).ok_or_else(|| {
            let names: Vec<&str> = GlobalKind::ALL.iter().map(|k| k.name()).collect();
            usage(
                py,
                format!(
                    "planner: unknown `{planner}`; the planners are {}",
                    names.join(", ")
                ),
            )
        })?;
        let names = planning::Names {
            planner: "planner",
            from: "start",
            to: "goal",
        };
        let world = &self.world;
        let json = py
            .detach(|| -> Result<_, Error> {
                let varied;
                let world = match slack {
                    Some(slack) => {
                        varied = world.variant("slack", |s| s.planning.slot_slack = slack)?;
                        &varied
                    }
                    None => world.as_ref(),
                };
                // The map the planners know: the estimate with radio.estimate.
                let radio = world.planners_map(seed, trial)?;
                let p = |(x, y): (f64, f64)| nav_core::DVec2::new(x, y);
                planning::plan(world, &radio, kind, (p(start), p(goal)), names)
            })
            .map_err(|e| raise(py, &e))?;
        serde_json::to_string(&json).map_err(|e| usage(py, e.to_string()))
    }

    /// `qosnav simulate --out`: the summary file's text, and with `trace`
    /// the trace's columns. `on_progress(n)` is called with the trials
    /// finished since its last call.
    #[pyo3(signature = (method, trials = None, seed = 0, duration_s = None, coordination = None, trace = false, on_progress = None))]
    #[allow(clippy::too_many_arguments)]
    fn simulate<'py>(
        &self,
        py: Python<'py>,
        method: &str,
        trials: Option<u64>,
        seed: u64,
        duration_s: Option<f64>,
        coordination: Option<&str>,
        trace: bool,
        on_progress: Option<Bound<'py, PyAny>>,
    ) -> PyResult<(String, Option<Bound<'py, PyDict>>)> {
        let world = &self.world;
        let method = Method::by_name(method).ok_or_else(|| {
            usage(
                py,
                format!(
                    "method: unknown `{method}`; the methods are {}",
                    Method::names()
                ),
            )
        })?;
        let coordination = match coordination {
            None => world.coordination(),
            Some(name) => Coordination::by_name(name).ok_or_else(|| {
                let names: Vec<&str> = Coordination::ALL.iter().map(|c| c.name()).collect();
                usage(
                    py,
                    format!(
                        "coordination: unknown `{name}`; the modes are {}",
                        names.join(", ")
                    ),
                )
            })?,
        };
        let method = method.with_coordination(coordination);
        let run = RunArgs {
            trials,
            seed,
            duration_s,
        };
        let options = run.options(world, 1, trace).map_err(|e| raise(py, &e))?;
        let (stop, done) = (AtomicBool::new(false), AtomicU64::new(0));
        let on_progress: Option<Py<PyAny>> = on_progress.map(Bound::unbind);
        let (result, interrupted) = py.detach(|| {
            std::thread::scope(|s| {
                let worker = s.spawn(|| {
                    simulate::run_in_memory(world, method, &options, &stop, || {
                        done.fetch_add(1, Ordering::Relaxed);
                    })
                });
                let mut reported = 0;
                let mut interrupted: Option<PyErr> = None;
                while !worker.is_finished() {
                    std::thread::sleep(POLL);
                    Python::attach(|py| {
                        if interrupted.is_none()
                            && let Err(e) = py.check_signals()
                        {
                            stop.store(true, Ordering::Relaxed);
                            interrupted = Some(e);
                        }
                        let n = done.load(Ordering::Relaxed);
                        if let (Some(cb), true) =
                            (&on_progress, n > reported && interrupted.is_none())
                        {
                            if let Err(e) = cb.bind(py).call1((n - reported,)) {
                                stop.store(true, Ordering::Relaxed);
                                interrupted = Some(e);
                            }
                            reported = n;
                        }
                    });
                }
                (worker.join(), interrupted)
            })
        });
        if let Some(e) = interrupted {
            return Err(e);
        }
        let run = match result {
            Ok(run) => run.map_err(|e| raise(py, &e))?,
            Err(_) => return Err(usage(py, "the simulation panicked".into())),
        };
        let trace = run.trace.map(|rows| trace_dict(py, &rows)).transpose()?;
        Ok((run.json, trace))
    }
}

/// What every per-cell dict has beside its values: `free` (ny, nx) and the
/// cell centres `x_m` (nx,) and `y_m` (ny,) in the map frame.
fn lattice(py: Python<'_>, world: &World, out: &Bound<'_, PyDict>) -> PyResult<()> {
    let g = world.geometry();
    let (nx, ny) = (g.nx() as usize, g.ny() as usize);
    let free = world.planning_map().free_mask();
    out.set_item("free", PyArray1::from_slice(py, free).reshape([ny, nx])?)?;
    let centre = |i: u32, j: u32| world.to_map(g.centre(nav_core::Cell::new(i, j)));
    let x: Vec<f64> = (0..g.nx()).map(|i| centre(i, 0).x).collect();
    let y: Vec<f64> = (0..g.ny()).map(|j| centre(0, j).y).collect();
    out.set_item("x_m", PyArray1::from_vec(py, x))?;
    out.set_item("y_m", PyArray1::from_vec(py, y))?;
    Ok(())
}

/// The trace's columns as numpy arrays, named as the CSV's header.
fn trace_dict<'py>(py: Python<'py>, rows: &[TraceLine]) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    let u64s = |f: fn(&TraceLine) -> u64| PyArray1::from_iter(py, rows.iter().map(f));
    let f64s = |f: fn(&TraceLine) -> f64| PyArray1::from_iter(py, rows.iter().map(f));
    out.set_item("trial", u64s(|r| r.trial))?;
    out.set_item("t_s", f64s(|r| r.t_s))?;
    out.set_item("agv", u64s(|r| r.agv as u64))?;
    out.set_item("x_m", f64s(|r| r.sample.x_m))?;
    out.set_item("y_m", f64s(|r| r.sample.y_m))?;
    out.set_item("theta_rad", f64s(|r| r.sample.theta_rad))?;
    out.set_item("v_mps", f64s(|r| r.sample.v_mps))?;
    out.set_item("omega_radps", f64s(|r| r.sample.omega_radps))?;
    out.set_item("se_bps_hz", f64s(|r| r.sample.se_bps_hz))?;
    out.set_item("task", u64s(|r| u64::from(r.sample.task)))?;
    if rows.first().is_some_and(|r| r.qos.is_some()) {
        let q = |r: &TraceLine| r.qos.unwrap_or((0, 0.0, false));
        out.set_item(
            "serving_bs",
            PyArray1::from_iter(py, rows.iter().map(|r| q(r).0)),
        )?;
        out.set_item(
            "rate_mbps",
            PyArray1::from_iter(py, rows.iter().map(|r| q(r).1)),
        )?;
        out.set_item(
            "outage",
            PyArray1::from_iter(py, rows.iter().map(|r| q(r).2)),
        )?;
    }
    Ok(out)
}

#[pymodule]
fn _qosnav(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyWorld>()?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
