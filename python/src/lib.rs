//! `uavmilp._core`: the Python face of the uavmilp library, a thin layer over its public API.
//!
//! Every figure, check and file comes from the library; this module only converts: Python
//! values to and from the scenario's TOML table ([`Scenario::from_toml_table_in`],
//! [`Scenario::to_toml_table`]), reports to NumPy arrays and the CLI's JSON, library errors
//! to Python exceptions named after the library's. Solves run on their own thread with the
//! GIL released; the calling thread waits and checks for signals, so that Ctrl-C sets the
//! library's interrupt flag as the CLI's handler does.
#![deny(missing_docs)]

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::time::Duration;

use numpy::{IntoPyArray, PyArray1};
use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyKeyboardInterrupt, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use uavmilp::observe::Quiet;
use uavmilp::output::{export::Format, json, plot};
use uavmilp::scenario::Formulation;
use uavmilp::{PlanOptions, Report, Scenario, ScenarioError as LibScenarioError, tradeoff};

create_exception!(
    uavmilp,
    Error,
    PyException,
    "Anything that stops a run before it has a result (`uavmilp::Error`)."
);
create_exception!(
    uavmilp,
    ScenarioError,
    Error,
    "A scenario that cannot be read or breaks an invariant (`uavmilp::ScenarioError`); \
     `field`, `value` and `expected` say which and why."
);
create_exception!(
    uavmilp,
    FrontError,
    Error,
    "A Pareto front that cannot be computed (`uavmilp::tradeoff::FrontError`)."
);

/// A `ScenarioError` as the Python exception, with its parts as attributes.
fn scenario_err(py: Python<'_>, e: &LibScenarioError) -> PyErr {
    let err = ScenarioError::new_err(e.to_string());
    let value = err.value(py);
    let (source, field, val, expected) = match e {
        LibScenarioError::Io { source_name, .. } | LibScenarioError::Parse { source_name, .. } => {
            (source_name.as_str(), None, None, None)
        }
        LibScenarioError::Invalid {
            source_name,
            field,
            value,
            expected,
        } => (
            source_name.as_str(),
            Some(field.as_str()),
            Some(value.as_str()),
            Some(expected.as_str()),
        ),
    };
    // Setting attributes on a fresh exception instance cannot fail short of memory.
    let _ = value.setattr("source_name", source);
    let _ = value.setattr("field", field);
    let _ = value.setattr("value", val);
    let _ = value.setattr("expected", expected);
    err
}

fn lib_err(py: Python<'_>, e: uavmilp::Error) -> PyErr {
    match e {
        uavmilp::Error::Scenario(s) => scenario_err(py, &s),
        other => Error::new_err(other.to_string()),
    }
}

/// A scenario error about one field, built here (a Python value the TOML cannot hold).
fn field_err(py: Python<'_>, source: &str, field: &str, value: &str, expected: &str) -> PyErr {
    scenario_err(
        py,
        &LibScenarioError::Invalid {
            source_name: source.to_string(),
            field: field.to_string(),
            value: value.to_string(),
            expected: expected.to_string(),
        },
    )
}

// ---------------------------------------------------------------------------------------
// Python values <-> TOML values

/// A Python value as a TOML value (`None` for Python's None: an absent field).
fn py_to_toml(obj: &Bound<'_, PyAny>, path: &str, source: &str) -> PyResult<Option<toml::Value>> {
    let py = obj.py();
    if obj.is_none() {
        return Ok(None);
    }
    if let Ok(b) = obj.cast::<PyBool>() {
        return Ok(Some(toml::Value::Boolean(b.is_true())));
    }
    if obj.cast::<PyInt>().is_ok() {
        return match obj.extract::<i64>() {
            Ok(i) => Ok(Some(toml::Value::Integer(i))),
            Err(_) => Err(field_err(
                py,
                source,
                path,
                &obj.repr()?.to_string(),
                "an integer that fits in 64 bits",
            )),
        };
    }
    if let Ok(f) = obj.cast::<PyFloat>() {
        return Ok(Some(toml::Value::Float(f.value())));
    }
    if let Ok(s) = obj.cast::<PyString>() {
        return Ok(Some(toml::Value::String(s.extract::<String>()?)));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        return dict_to_table(d, path, source).map(|t| Some(toml::Value::Table(t)));
    }
    if obj.cast::<PyList>().is_ok() || obj.cast::<PyTuple>().is_ok() {
        let mut items = Vec::new();
        for (i, item) in obj.try_iter()?.enumerate() {
            let item_path = format!("{path}[{i}]");
            match py_to_toml(&item?, &item_path, source)? {
                Some(v) => items.push(v),
                None => {
                    return Err(field_err(py, source, &item_path, "None", "a value"));
                }
            }
        }
        return Ok(Some(toml::Value::Array(items)));
    }
    // NumPy arrays and scalars: through their Python equivalents.
    if let Some(tolist) = obj.getattr_opt("tolist")? {
        let plain = tolist.call0()?;
        if !plain.is(obj) {
            return py_to_toml(&plain, path, source);
        }
    }
    Err(field_err(
        py,
        source,
        path,
        &obj.repr()?.to_string(),
        "a number, string, boolean, list or dict",
    ))
}

fn dict_to_table(d: &Bound<'_, PyDict>, path: &str, source: &str) -> PyResult<toml::Table> {
    let mut table = toml::Table::new();
    for (k, v) in d.iter() {
        let key: String = k.extract().map_err(|_| {
            PyTypeError::new_err(format!(
                "{source}: {}: keys must be strings, got {}",
                if path.is_empty() { "<top level>" } else { path },
                k.repr().map(|r| r.to_string()).unwrap_or_default()
            ))
        })?;
        let child = if path.is_empty() {
            key.clone()
        } else {
            format!("{path}.{key}")
        };
        if let Some(value) = py_to_toml(&v, &child, source)? {
            table.insert(key, value);
        }
    }
    Ok(table)
}

fn toml_to_py<'py>(py: Python<'py>, v: &toml::Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        toml::Value::String(s) => PyString::new(py, s).into_any(),
        toml::Value::Integer(i) => i.into_pyobject(py)?.into_any(),
        toml::Value::Float(f) => PyFloat::new(py, *f).into_any(),
        toml::Value::Boolean(b) => PyBool::new(py, *b).to_owned().into_any(),
        toml::Value::Datetime(d) => PyString::new(py, &d.to_string()).into_any(),
        toml::Value::Array(items) => {
            let list = PyList::empty(py);
            for item in items {
                list.append(toml_to_py(py, item)?)?;
            }
            list.into_any()
        }
        toml::Value::Table(t) => table_to_py(py, t)?.into_any(),
    })
}

fn table_to_py<'py>(py: Python<'py>, t: &toml::Table) -> PyResult<Bound<'py, PyDict>> {
    let dict = PyDict::new(py);
    for (k, v) in t {
        dict.set_item(k, toml_to_py(py, v)?)?;
    }
    Ok(dict)
}

fn json_to_py<'py>(py: Python<'py>, v: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        serde_json::Value::Null => py.None().into_bound(py),
        serde_json::Value::Bool(b) => PyBool::new(py, *b).to_owned().into_any(),
        serde_json::Value::Number(n) => match (n.as_i64(), n.as_u64()) {
            (Some(i), _) => i.into_pyobject(py)?.into_any(),
            (None, Some(u)) => u.into_pyobject(py)?.into_any(),
            _ => PyFloat::new(py, n.as_f64().unwrap_or(f64::NAN)).into_any(),
        },
        serde_json::Value::String(s) => PyString::new(py, s).into_any(),
        serde_json::Value::Array(items) => {
            let list = PyList::empty(py);
            for item in items {
                list.append(json_to_py(py, item)?)?;
            }
            list.into_any()
        }
        serde_json::Value::Object(map) => {
            let dict = PyDict::new(py);
            for (k, v) in map {
                dict.set_item(k, json_to_py(py, v)?)?;
            }
            dict.into_any()
        }
    })
}

// ---------------------------------------------------------------------------------------
// Dotted paths into the scenario table (`objective.mu_risk`, `radars[0].position_km`)

#[derive(Debug)]
enum Step {
    Key(String),
    Index(usize),
}

fn parse_path(path: &str) -> Option<Vec<Step>> {
    let mut steps = Vec::new();
    for part in path.split('.') {
        let (key, mut rest) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        if key.is_empty() {
            return None;
        }
        steps.push(Step::Key(key.to_string()));
        while !rest.is_empty() {
            let close = rest.find(']')?;
            let index: usize = rest.strip_prefix('[')?[..close - 1].parse().ok()?;
            steps.push(Step::Index(index));
            rest = &rest[close + 1..];
        }
    }
    Some(steps)
}

/// Sets (or with `None` removes) the value at `path`, making missing tables on the way. The
/// table is a scratch copy: on error the caller drops it.
fn set_path(
    py: Python<'_>,
    table: &mut toml::Table,
    path: &str,
    value: Option<toml::Value>,
    source: &str,
) -> PyResult<()> {
    let steps = parse_path(path).ok_or_else(|| {
        field_err(
            py,
            source,
            path,
            path,
            "a dotted path such as `objective.mu_risk` or `radars[0].position_km`",
        )
    })?;
    let bad = |expected: String| field_err(py, source, path, "(path)", &expected);
    let out_of_range = |n: usize| bad(format!("an index below {n} (the list has {n} entries)"));
    let mut root = toml::Value::Table(std::mem::take(table));
    let (last, init) = steps.split_last().expect("a path has a step");
    let mut node = &mut root;
    for step in init {
        node = match (step, node) {
            (Step::Key(k), toml::Value::Table(t)) => t
                .entry(k.clone())
                .or_insert_with(|| toml::Value::Table(toml::Table::new())),
            (Step::Index(i), toml::Value::Array(a)) => {
                let n = a.len();
                a.get_mut(*i).ok_or_else(|| out_of_range(n))?
            }
            (Step::Key(k), _) => return Err(bad(format!("a table before `.{k}`"))),
            (Step::Index(_), _) => return Err(bad("a list before `[…]`".into())),
        };
    }
    match (last, node) {
        (Step::Key(k), toml::Value::Table(t)) => {
            match value {
                Some(v) => t.insert(k.clone(), v),
                None => t.remove(k),
            };
        }
        (Step::Index(i), toml::Value::Array(a)) => {
            let n = a.len();
            let slot = a.get_mut(*i).ok_or_else(|| out_of_range(n))?;
            *slot = value.ok_or_else(|| bad("a value (a list entry cannot be None)".into()))?;
        }
        (Step::Key(k), _) => return Err(bad(format!("a table before `.{k}`"))),
        (Step::Index(_), _) => return Err(bad("a list before `[…]`".into())),
    }
    if let toml::Value::Table(t) = root {
        *table = t;
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------
// Scenario

/// A validated scenario. Build it with `from_toml`, `from_dict` or `paper_fig6`; change it
/// with `replace`, which validates again and returns a new scenario.
#[pyclass(name = "Scenario", module = "uavmilp", frozen)]
#[derive(Clone)]
struct PyScenario {
    inner: Scenario,
    /// Where the tables it names (`detection.rcs_table`, `pd_table`) are read from.
    base_dir: PathBuf,
}

impl PyScenario {
    fn from_table(
        py: Python<'_>,
        table: toml::Table,
        source: &str,
        base_dir: PathBuf,
    ) -> PyResult<PyScenario> {
        let inner = Scenario::from_toml_table_in(table, source, &base_dir)
            .map_err(|e| scenario_err(py, &e))?;
        Ok(PyScenario { inner, base_dir })
    }

    fn source(&self) -> String {
        self.inner.display_name().to_string()
    }
}

#[pymethods]
impl PyScenario {
    /// Reads and validates a TOML scenario file.
    #[staticmethod]
    fn from_toml(py: Python<'_>, path: PathBuf) -> PyResult<PyScenario> {
        let inner = Scenario::from_file(&path).map_err(|e| scenario_err(py, &e))?;
        let base_dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        Ok(PyScenario { inner, base_dir })
    }

    /// Parses and validates a scenario from TOML text.
    #[staticmethod]
    #[pyo3(signature = (text, *, source_name = "<string>", base_dir = None))]
    fn from_toml_str(
        py: Python<'_>,
        text: &str,
        source_name: &str,
        base_dir: Option<PathBuf>,
    ) -> PyResult<PyScenario> {
        let base_dir = base_dir.unwrap_or_default();
        let inner = Scenario::from_toml_str_in(text, source_name, &base_dir)
            .map_err(|e| scenario_err(py, &e))?;
        Ok(PyScenario { inner, base_dir })
    }

    /// Builds and validates a scenario from a dict of the TOML's fields.
    #[staticmethod]
    #[pyo3(signature = (d, *, source_name = "<dict>", base_dir = None))]
    fn from_dict(
        py: Python<'_>,
        d: &Bound<'_, PyDict>,
        source_name: &str,
        base_dir: Option<PathBuf>,
    ) -> PyResult<PyScenario> {
        let table = dict_to_table(d, "", source_name)?;
        PyScenario::from_table(py, table, source_name, base_dir.unwrap_or_default())
    }

    /// The built-in scenario of the paper's Figure 6.
    #[staticmethod]
    fn paper_fig6() -> PyScenario {
        PyScenario {
            inner: Scenario::paper_fig6(),
            base_dir: PathBuf::new(),
        }
    }

    /// The scenario as a dict of the TOML's fields (absent optional fields left out).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        table_to_py(py, &self.inner.to_toml_table())
    }

    /// The scenario as TOML text (reads back to an equal scenario).
    fn to_toml(&self) -> String {
        toml::to_string(&self.inner.to_toml_table()).expect("a TOML table prints")
    }

    /// A new scenario with the fields at dotted paths replaced (None removes an optional
    /// field), validated as a file is.
    #[pyo3(signature = (**changes))]
    fn replace(&self, py: Python<'_>, changes: Option<&Bound<'_, PyDict>>) -> PyResult<PyScenario> {
        let source = self.source();
        let mut table = self.inner.to_toml_table();
        if let Some(changes) = changes {
            for (k, v) in changes.iter() {
                let path: String = k.extract()?;
                let value = py_to_toml(&v, &path, &source)?;
                set_path(py, &mut table, &path, value, &source)?;
            }
        }
        PyScenario::from_table(py, table, &source, self.base_dir.clone())
    }

    /// The scenario's name (`name`, or "scenario" where it has none).
    #[getter]
    fn name(&self) -> String {
        self.inner.display_name().to_string()
    }

    /// The directory the tables it names are read from.
    #[getter]
    fn base_dir(&self) -> PathBuf {
        self.base_dir.clone()
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .cast::<PyScenario>()
            .is_ok_and(|o| o.get().inner == self.inner)
    }

    fn __repr__(&self) -> String {
        format!(
            "Scenario(name={:?}, radars={}, obstacles={}, horizon_steps={}, dt_s={})",
            self.inner.display_name(),
            self.inner.radars.len(),
            self.inner.obstacles.len(),
            self.inner.time.horizon_steps,
            self.inner.time.dt_s
        )
    }
}

// ---------------------------------------------------------------------------------------
// Solving with the GIL released and Ctrl-C wired to the interrupt flag

/// Runs `job` on its own thread with the GIL released. The caller waits in slices and checks
/// for signals between them: the first signal (Ctrl-C) sets the interrupt flag, so the solve
/// stops and keeps its incumbent (status "interrupted", as in the CLI); a second one raises
/// at once and leaves the solver to stop on its own.
fn interruptible<T, F>(py: Python<'_>, job: F) -> PyResult<T>
where
    T: Send + 'static,
    F: FnOnce(Arc<AtomicBool>) -> T + Send + 'static,
{
    let flag = Arc::new(AtomicBool::new(false));
    let slot: Arc<(Mutex<Option<std::thread::Result<T>>>, Condvar)> =
        Arc::new((Mutex::new(None), Condvar::new()));
    {
        let (flag, slot) = (flag.clone(), slot.clone());
        std::thread::Builder::new()
            .name("uavmilp-solve".into())
            .spawn(move || {
                let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| job(flag)));
                let (lock, ready) = &*slot;
                *lock.lock().unwrap_or_else(|p| p.into_inner()) = Some(result);
                ready.notify_all();
            })
            .map_err(|e| Error::new_err(format!("cannot start the solver thread: {e}")))?;
    }
    loop {
        let done = py.detach(|| {
            let (lock, ready) = &*slot;
            let guard = lock.lock().unwrap_or_else(|p| p.into_inner());
            let (mut guard, _) = ready
                .wait_timeout_while(guard, Duration::from_millis(50), |r| r.is_none())
                .unwrap_or_else(|p| p.into_inner());
            guard.take()
        });
        match done {
            Some(Ok(value)) => return Ok(value),
            Some(Err(panic)) => {
                let what = panic
                    .downcast_ref::<String>()
                    .cloned()
                    .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                    .unwrap_or_else(|| "unknown".into());
                return Err(Error::new_err(format!("the solver panicked: {what}")));
            }
            None => {
                if let Err(e) = py.check_signals() {
                    if flag.swap(true, Ordering::SeqCst) {
                        return Err(e);
                    }
                    if !e.is_instance_of::<PyKeyboardInterrupt>(py) {
                        // Another handler raised: stop the solve and report that instead.
                        return Err(e);
                    }
                }
            }
        }
    }
}

fn parse_formulation(word: &str) -> PyResult<Formulation> {
    toml::Value::String(word.to_string())
        .try_into::<Formulation>()
        .map_err(|_| {
            PyValueError::new_err(format!(
                "formulation = {word:?}: expected \"decomposed\", \"canonical\" or \"paper\""
            ))
        })
}

/// The scenario with the keyword overrides of `plan` applied and validated again, so that a
/// bad override is reported as the field it sets (`objective.mu_risk`, `solver.time_limit_s`).
fn with_overrides(
    py: Python<'_>,
    scenario: &PyScenario,
    mu_risk: Option<f64>,
    time_limit_s: Option<f64>,
    gap: Option<f64>,
    formulation: Option<&str>,
) -> PyResult<Scenario> {
    let mut s = scenario.inner.clone();
    if let Some(mu) = mu_risk {
        s.objective.mu_risk = mu;
    }
    if let Some(t) = time_limit_s {
        s.solver.time_limit_s = t;
    }
    if let Some(g) = gap {
        s.solver.mip_rel_gap = g;
    }
    if let Some(f) = formulation {
        s.model.formulation = parse_formulation(f)?;
    }
    uavmilp::scenario::validate(&s).map_err(|issue| {
        field_err(
            py,
            scenario.inner.display_name(),
            &issue.field,
            &issue.value,
            &issue.expected,
        )
    })?;
    Ok(s)
}

fn options(threads: usize, log: bool, interrupt: Arc<AtomicBool>) -> PlanOptions {
    PlanOptions {
        threads,
        log,
        interrupt: Some(interrupt),
        ..PlanOptions::default()
    }
}

// ---------------------------------------------------------------------------------------
// Report

/// Everything a planning run found; figures are None where they do not exist.
#[pyclass(name = "Report", module = "uavmilp", frozen)]
struct PyReport {
    inner: Report,
    scenario: PyScenario,
}

/// A float column of the trajectory: its name and how to read it from a JSON row.
type Column = (&'static str, fn(&json::TrajectoryRow) -> f64);

fn column<'py>(py: Python<'py>, v: Vec<f64>) -> Bound<'py, PyArray1<f64>> {
    v.into_pyarray(py)
}

#[pymethods]
impl PyReport {
    /// How it ended, the JSON word: "optimal", "time_limit", "interrupted", "infeasible",
    /// "unbounded", "error" or "receding".
    #[getter]
    fn status(&self) -> String {
        match serde_json::to_value(self.inner.status) {
            Ok(serde_json::Value::String(s)) => s,
            _ => unreachable!("a status serialises to a word"),
        }
    }

    /// Why, in words, where the status needs it.
    #[getter]
    fn message(&self) -> Option<String> {
        self.inner.message.clone()
    }

    /// Objective J of the trajectory.
    #[getter]
    fn objective(&self) -> Option<f64> {
        self.inner.objective
    }

    /// Best proven lower bound on J.
    #[getter]
    fn best_bound(&self) -> Option<f64> {
        self.inner.best_bound
    }

    /// Relative MIP gap.
    #[getter]
    fn mip_gap(&self) -> Option<f64> {
        self.inner.mip_gap
    }

    /// Arrival step.
    #[getter]
    fn arrival_step(&self) -> Option<usize> {
        self.inner.arrival_step()
    }

    /// Arrival time in seconds.
    #[getter]
    fn arrival_time_s(&self) -> Option<f64> {
        self.inner.arrival_time_s()
    }

    /// Linearised exposure (D × s).
    #[getter]
    fn exposure_linear(&self) -> Option<f64> {
        self.inner.exposure.as_ref().map(|e| e.exposure_linear)
    }

    /// True exposure (D × s).
    #[getter]
    fn exposure_true(&self) -> Option<f64> {
        self.inner.exposure.as_ref().map(|e| e.exposure_true)
    }

    /// Exact mission probability of detection, where the radars have P_D models.
    #[getter]
    fn detection_probability(&self) -> Option<f64> {
        self.inner
            .exposure
            .as_ref()
            .and_then(|e| e.detection_probability)
    }

    /// True when there is a trajectory and the independent verifier passed it.
    #[getter]
    fn verified(&self) -> bool {
        self.inner.has_verified_trajectory()
    }

    /// Solver time in seconds.
    #[getter]
    fn solve_time_s(&self) -> f64 {
        self.inner.solve_time_s
    }

    /// Risk fit and model building time in seconds.
    #[getter]
    fn build_time_s(&self) -> f64 {
        self.inner.build_time_s
    }

    /// Branch-and-bound nodes.
    #[getter]
    fn nodes(&self) -> u64 {
        self.inner.nodes
    }

    /// The encoding used: "decomposed", "canonical" or "paper".
    #[getter]
    fn formulation(&self) -> String {
        match serde_json::to_value(self.inner.formulation) {
            Ok(serde_json::Value::String(s)) => s,
            _ => unreachable!("a formulation serialises to a word"),
        }
    }

    /// The scenario that was planned (with the overrides of `plan` applied).
    #[getter]
    fn scenario(&self) -> PyScenario {
        self.scenario.clone()
    }

    /// The trajectory from t = 0 to arrival as NumPy arrays, the columns of the JSON's
    /// `trajectory` rows: `t`, `time_s`, `x_km`, `y_km`, `vx_kmh`, `vy_kmh`, `ux_ms2`,
    /// `uy_ms2` (NaN at arrival), `cell` (NaN where the model chose none). Empty arrays
    /// without a trajectory.
    #[getter]
    fn trajectory<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let rows = json::trajectory_rows(&self.inner);
        let d = PyDict::new(py);
        let t: Vec<i64> = rows.iter().map(|r| r.t as i64).collect();
        d.set_item("t", t.into_pyarray(py))?;
        let cols: [Column; 8] = [
            ("time_s", |r| r.time_s),
            ("x_km", |r| r.x_km),
            ("y_km", |r| r.y_km),
            ("vx_kmh", |r| r.vx_kmh),
            ("vy_kmh", |r| r.vy_kmh),
            ("ux_ms2", |r| r.ux_ms2.unwrap_or(f64::NAN)),
            ("uy_ms2", |r| r.uy_ms2.unwrap_or(f64::NAN)),
            ("cell", |r| r.cell.map_or(f64::NAN, |c| c as f64)),
        ];
        for (name, get) in cols {
            d.set_item(name, column(py, rows.iter().map(get).collect()))?;
        }
        Ok(d)
    }

    /// The trajectory as a pandas DataFrame, one row per step (the columns of `trajectory`).
    fn to_pandas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let pandas = py.import("pandas")?;
        pandas.getattr("DataFrame")?.call1((self.trajectory(py)?,))
    }

    /// The report as the CLI's `--json` prints it (same schema).
    fn to_json(&self) -> String {
        json::to_json(&self.inner)
    }

    /// The report as a dict (the JSON, parsed).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let v = serde_json::to_value(json::JsonReport::of(&self.inner)).expect("reports serialise");
        json_to_py(py, &v)
    }

    /// The trajectory as the CLI's `--csv` writes it.
    fn to_csv(&self) -> String {
        uavmilp::output::csv::to_csv_for(&self.scenario.inner, &self.inner)
    }

    /// Writes the trajectory in the format the extension of `path` names (`.geojson`,
    /// `.kml`, `.plan`, `.waypoints`, `.csv`), as the CLI's `--export`.
    fn export(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        let format = Format::of_path(&path).ok_or_else(|| {
            PyValueError::new_err(format!(
                "{}: expected one of the extensions {}",
                path.display(),
                Format::EXTENSIONS.join(", ")
            ))
        })?;
        let text = format
            .render(&self.scenario.inner, &self.inner)
            .map_err(|e| lib_err(py, e))?;
        uavmilp::output::write_atomic(&path, text.as_bytes()).map_err(|e| lib_err(py, e))
    }

    fn __repr__(&self) -> String {
        let opt = |v: Option<f64>| v.map_or_else(|| "None".to_string(), |v| v.to_string());
        format!(
            "Report(status={:?}, objective={}, arrival_time_s={}, verified={})",
            self.status(),
            opt(self.inner.objective),
            opt(self.inner.arrival_time_s()),
            if self.inner.has_verified_trajectory() {
                "True"
            } else {
                "False"
            }
        )
    }
}

// ---------------------------------------------------------------------------------------
// Functions

/// Plans a scenario: the whole job of the CLI's `solve` (fit, build, solve, verify).
#[pyfunction]
#[pyo3(signature = (scenario, *, mu_risk = None, time_limit_s = None, gap = None,
                    formulation = None, threads = 1, log = false))]
#[allow(clippy::too_many_arguments)]
fn plan(
    py: Python<'_>,
    scenario: &PyScenario,
    mu_risk: Option<f64>,
    time_limit_s: Option<f64>,
    gap: Option<f64>,
    formulation: Option<&str>,
    threads: usize,
    log: bool,
) -> PyResult<PyReport> {
    let s = with_overrides(py, scenario, mu_risk, time_limit_s, gap, formulation)?;
    let job_scenario = s.clone();
    let report = interruptible(py, move |flag| {
        uavmilp::plan(&job_scenario, &options(threads, log, flag))
    })?
    .map_err(|e| lib_err(py, e))?;
    Ok(PyReport {
        inner: report,
        scenario: PyScenario {
            inner: s,
            base_dir: scenario.base_dir.clone(),
        },
    })
}

/// Solves the scenario once per risk weight μ2, in parallel (`uavmilp::tradeoff::sweep`).
#[pyfunction]
#[pyo3(signature = (scenario, mu_risk, *, time_limit_s = None, gap = None, formulation = None))]
fn sweep(
    py: Python<'_>,
    scenario: &PyScenario,
    mu_risk: Vec<f64>,
    time_limit_s: Option<f64>,
    gap: Option<f64>,
    formulation: Option<&str>,
) -> PyResult<Vec<(f64, PyReport)>> {
    let s = with_overrides(py, scenario, None, time_limit_s, gap, formulation)?;
    for (i, &mu) in mu_risk.iter().enumerate() {
        let mut one = s.clone();
        one.objective.mu_risk = mu;
        uavmilp::scenario::validate(&one).map_err(|issue| {
            field_err(
                py,
                s.display_name(),
                &format!("mu_risk[{i}] ({})", issue.field),
                &issue.value,
                &issue.expected,
            )
        })?;
    }
    let job_scenario = s.clone();
    let points = interruptible(py, move |flag| {
        tradeoff::sweep(&job_scenario, &mu_risk, &options(1, false, flag), &Quiet)
    })?
    .map_err(|e| lib_err(py, e))?;
    Ok(points
        .into_iter()
        .map(|p| {
            let mut planned = s.clone();
            planned.objective.mu_risk = p.parameter;
            (
                p.parameter,
                PyReport {
                    inner: p.report,
                    scenario: PyScenario {
                        inner: planned,
                        base_dir: scenario.base_dir.clone(),
                    },
                },
            )
        })
        .collect())
}

/// One Pareto point of `front`.
#[pyclass(name = "FrontPoint", module = "uavmilp", frozen)]
struct PyFrontPoint {
    #[pyo3(get)]
    budget: Option<f64>,
    #[pyo3(get)]
    arrival_time_s: f64,
    #[pyo3(get)]
    exposure_linear: f64,
    #[pyo3(get)]
    exposure_true: f64,
    #[pyo3(get)]
    supported: bool,
    #[pyo3(get)]
    report: Py<PyReport>,
}

#[pymethods]
impl PyFrontPoint {
    fn __repr__(&self) -> String {
        format!(
            "FrontPoint(budget={}, arrival_time_s={}, exposure_linear={:e}, exposure_true={:e}, supported={})",
            self.budget
                .map_or_else(|| "None".to_string(), |b| format!("{b:e}")),
            self.arrival_time_s,
            self.exposure_linear,
            self.exposure_true,
            if self.supported { "True" } else { "False" }
        )
    }
}

/// The Pareto front of arrival time against linearised exposure by the ε-constraint method
/// with `inner` budgets between the extremes (`uavmilp::tradeoff::front`).
#[pyfunction]
#[pyo3(signature = (scenario, inner = 5, *, time_limit_s = None, gap = None, formulation = None))]
fn front(
    py: Python<'_>,
    scenario: &PyScenario,
    inner: usize,
    time_limit_s: Option<f64>,
    gap: Option<f64>,
    formulation: Option<&str>,
) -> PyResult<Vec<PyFrontPoint>> {
    let s = with_overrides(py, scenario, None, time_limit_s, gap, formulation)?;
    let job_scenario = s.clone();
    let front = interruptible(py, move |flag| {
        tradeoff::front(&job_scenario, inner, &options(1, false, flag), &Quiet)
    })?
    .map_err(|e| match e {
        tradeoff::FrontError::Plan(e) => lib_err(py, e),
        other => FrontError::new_err(other.to_string()),
    })?;
    // A solve that did not end optimal costs its point, not the front: say so as a warning.
    let warnings = py.import("warnings")?;
    for note in &front.notes {
        warnings.call_method1("warn", (format!("front incomplete: {note}"),))?;
    }
    front
        .points
        .into_iter()
        .map(|p| {
            Ok(PyFrontPoint {
                budget: p.budget,
                arrival_time_s: p.arrival_time_s,
                exposure_linear: p.exposure_linear,
                exposure_true: p.exposure_true,
                supported: p.supported,
                report: Py::new(
                    py,
                    PyReport {
                        inner: p.report,
                        scenario: PyScenario {
                            inner: s.clone(),
                            base_dir: scenario.base_dir.clone(),
                        },
                    },
                )?,
            })
        })
        .collect()
}

/// Draws the scenario and the reports' trajectories into one figure (`.svg` or `.png`), as
/// the CLI's `--plot`; `labels` name the tracks in the legend.
#[pyfunction]
#[pyo3(signature = (scenario, reports, path, labels = None))]
fn plot_trajectories(
    py: Python<'_>,
    scenario: &PyScenario,
    reports: Vec<Py<PyReport>>,
    path: PathBuf,
    labels: Option<Vec<String>>,
) -> PyResult<()> {
    if let Some(l) = &labels
        && l.len() != reports.len()
    {
        return Err(PyValueError::new_err(format!(
            "labels: {} labels for {} reports: expected one per report",
            l.len(),
            reports.len()
        )));
    }
    let tracks: Vec<plot::Track<'_>> = reports
        .iter()
        .enumerate()
        .map(|(i, r)| plot::Track {
            label: labels
                .as_ref()
                .map_or_else(|| format!("track {}", i + 1), |l| l[i].clone()),
            report: &r.get().inner,
        })
        .collect();
    plot::plot_trajectories(&scenario.inner, &tracks, &path).map_err(|e| lib_err(py, e))
}

/// Draws the paper's Figures 4 and 5 (D and D_L) and their relative error into `dir`, one
/// file each with extension `ext` ("svg" or "png"); returns the paths.
#[pyfunction]
#[pyo3(signature = (scenario, dir, ext = "png"))]
fn plot_risk_maps(
    py: Python<'_>,
    scenario: &PyScenario,
    dir: PathBuf,
    ext: &str,
) -> PyResult<Vec<PathBuf>> {
    plot::plot_risk_maps(&scenario.inner, &dir, ext).map_err(|e| lib_err(py, e))
}

/// Draws a Pareto front (`front`'s points) into `path` (`.svg` or `.png`).
#[pyfunction]
#[pyo3(signature = (points, path, title = "time against exposure"))]
fn plot_front(
    py: Python<'_>,
    points: Vec<Py<PyFrontPoint>>,
    path: PathBuf,
    title: &str,
) -> PyResult<()> {
    let marks: Vec<plot::FrontMark> = points
        .iter()
        .map(|p| {
            let p = p.get();
            plot::FrontMark {
                arrival_time_s: p.arrival_time_s,
                exposure_linear: p.exposure_linear,
                exposure_true: p.exposure_true,
                supported: p.supported,
            }
        })
        .collect();
    plot::plot_front(title, &marks, &path).map_err(|e| lib_err(py, e))
}

/// The module `uavmilp._core`.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("Error", py.get_type::<Error>())?;
    m.add("ScenarioError", py.get_type::<ScenarioError>())?;
    m.add("FrontError", py.get_type::<FrontError>())?;
    m.add_class::<PyScenario>()?;
    m.add_class::<PyReport>()?;
    m.add_class::<PyFrontPoint>()?;
    m.add_function(wrap_pyfunction!(plan, m)?)?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(front, m)?)?;
    m.add_function(wrap_pyfunction!(plot_trajectories, m)?)?;
    m.add_function(wrap_pyfunction!(plot_risk_maps, m)?)?;
    m.add_function(wrap_pyfunction!(plot_front, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
