//! Bindings of the exact partial-information solver (`sensynth.exact`).

use crate::arrays::{arg_ids, natural};
use crate::errors::{error_of_class, IntoPy};
use crate::game::Game;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use sensynth_core::exact::{self, controller, verify, Mode, Move, Objective, Options, Progress};
use std::time::Duration;

/// A move as (kind, id): kind `"sense"` (sensor index) or `"act"` (system action id).
type MoveTuple = (&'static str, u32);

fn move_tuple(m: Move) -> MoveTuple {
    match m {
        Move::Sense(i) => ("sense", i),
        Move::Act(a) => ("act", a),
    }
}

fn parse_move(kind: &str, id: u32) -> PyResult<Move> {
    match kind {
        "sense" => Ok(Move::Sense(id)),
        "act" => Ok(Move::Act(id)),
        _ => Err(error_of_class(
            "InvalidArgumentError",
            format!("step(): move kind must be 'sense' or 'act', got {kind:?}"),
        )),
    }
}

fn ids(game: &sensynth_core::game::Game, obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<u32>> {
    let raw = arg_ids(obj, what)?;
    let mut out = Vec::with_capacity(raw.len());
    for q in raw {
        out.push(game.graph.check_state(q, what).py()?);
    }
    out.sort_unstable();
    out.dedup();
    Ok(out)
}

#[derive(Clone)]
enum Inner {
    Sure(exact::SureController),
    AlmostSure(exact::AlmostSureController),
}

fn strategy(inner: &Inner) -> verify::ExactStrategy<'_> {
    match inner {
        Inner::Sure(c) => verify::ExactStrategy::Sure(c),
        Inner::AlmostSure(c) => verify::ExactStrategy::AlmostSure(c),
    }
}

/// An exact winning strategy as a finite controller (core object; see `sensynth.exact`).
#[pyclass(frozen, module = "sensynth._core")]
pub struct ExactController {
    inner: Inner,
}

impl ExactController {
    fn core_game(&self) -> &std::sync::Arc<sensynth_core::game::Game> {
        match &self.inner {
            Inner::Sure(c) => c.game(),
            Inner::AlmostSure(c) => c.game(),
        }
    }

    fn sensing_flag(&self) -> bool {
        match &self.inner {
            Inner::Sure(c) => c.sensing(),
            Inner::AlmostSure(c) => c.sensing(),
        }
    }
}

#[pymethods]
impl ExactController {
    /// `"sure"` (memory: knowledge and obligation set) or `"almost-sure"` (knowledge only).
    #[getter]
    fn kind(&self) -> &'static str {
        match self.inner {
            Inner::Sure(_) => "sure",
            Inner::AlmostSure(_) => "almost-sure",
        }
    }

    /// May the controller sense?
    #[getter]
    fn sensing(&self) -> bool {
        self.sensing_flag()
    }

    /// Was sensing reduced to observation (the controller reads the sensors that split its
    /// knowledge set until it is closed, then acts)?
    #[getter]
    fn sensing_reduced(&self) -> bool {
        match &self.inner {
            Inner::Sure(c) => c.sensing_reduced(),
            Inner::AlmostSure(c) => c.sensing_reduced(),
        }
    }

    /// The game the controller plays.
    #[getter]
    fn game(&self) -> Game {
        Game {
            inner: self.core_game().clone(),
        }
    }

    /// The winning moves at a system knowledge set (with its obligation set for a sure
    /// controller), as (kind, id) pairs; empty where the knowledge set is losing.
    #[pyo3(signature = (knowledge, obligation = None))]
    fn choices(
        &self,
        knowledge: &Bound<'_, PyAny>,
        obligation: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Vec<MoveTuple>> {
        let g = self.core_game();
        let k = ids(g, knowledge, "choices(): knowledge")?;
        let k = controller::check_knowledge(g, &k, "choices()").py()?;
        let o = match obligation {
            Some(o) => ids(g, o, "choices(): obligation")?,
            None => Vec::new(),
        };
        if let Some(&q) = o.iter().find(|q| k.binary_search(q).is_err()) {
            return Err(error_of_class(
                "InvalidArgumentError",
                format!("choices(): obligation state {q} is not in the knowledge set"),
            ));
        }
        Ok(match &self.inner {
            Inner::Sure(c) => c.choices(&k, &o),
            Inner::AlmostSure(c) => c.choices(&k),
        }
        .into_iter()
        .map(move_tuple)
        .collect())
    }

    /// Is the knowledge set (with its obligation set) winning?
    #[pyo3(signature = (knowledge, obligation = None))]
    fn is_winning(
        &self,
        knowledge: &Bound<'_, PyAny>,
        obligation: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<bool> {
        let g = self.core_game();
        let k = controller::check_knowledge(
            g,
            &ids(g, knowledge, "is_winning(): knowledge")?,
            "is_winning()",
        )
        .py()?;
        let o = match obligation {
            Some(o) => ids(g, o, "is_winning(): obligation")?,
            None => Vec::new(),
        };
        Ok(match &self.inner {
            Inner::Sure(c) => c.rank(&k, &o).is_some(),
            Inner::AlmostSure(c) => c.is_winning(&k),
        })
    }

    /// Verify the controller in closed loop (at most `max_configurations`); a dict as
    /// `sensynth.verify` reads (GIL released).
    fn verify<'py>(
        &self,
        py: Python<'py>,
        max_configurations: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let max = natural(max_configurations, "verify(): max_configurations")?;
        let inner = self.inner.clone();
        let v = py
            .detach(move || verify::verify_exact(strategy(&inner), max))
            .py()?;
        crate::closed_loop::verification_dict(py, &v)
    }

    /// Run the controller `steps` steps against the uniform environment from `seed`; the
    /// totals as a dict (GIL released).
    fn simulate<'py>(
        &self,
        py: Python<'py>,
        steps: &Bound<'py, PyAny>,
        seed: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let steps = natural(steps, "simulate_exact(): steps")?;
        let seed = natural(seed, "simulate_exact(): seed")?;
        let inner = self.inner.clone();
        let r = py
            .detach(move || verify::simulate_exact(strategy(&inner), steps, seed))
            .py()?;
        let d = PyDict::new(py);
        d.set_item("steps", r.steps)?;
        d.set_item("sensing_actions", r.sensing_actions)?;
        d.set_item("physical_actions", r.physical_actions)?;
        d.set_item("environment_moves", r.environment_moves)?;
        d.set_item("f_visits", r.f_visits)?;
        d.set_item("max_knowledge", r.max_knowledge)?;
        d.set_item("stopped", r.stopped)?;
        Ok(d)
    }

    /// The memory after a move (`kind` `"sense"`/`"act"`, or None for an environment move)
    /// with its result (the observation after a physical move, 1/0 a sensing answer):
    /// (knowledge, obligation).
    #[pyo3(signature = (knowledge, obligation, kind, id, result))]
    fn step(
        &self,
        knowledge: &Bound<'_, PyAny>,
        obligation: &Bound<'_, PyAny>,
        kind: Option<&str>,
        id: &Bound<'_, PyAny>,
        result: &Bound<'_, PyAny>,
    ) -> PyResult<(Vec<u32>, Vec<u32>)> {
        let g = self.core_game();
        let k = controller::check_knowledge(g, &ids(g, knowledge, "step(): knowledge")?, "step()")
            .py()?;
        let o = ids(g, obligation, "step(): obligation")?;
        let mv = match kind {
            Some(kind) => Some(parse_move(kind, natural(id, "step(): id")? as u32)?),
            None => None,
        };
        let r = natural(result, "step(): result")?;
        let r = u32::try_from(r).map_err(|_| {
            error_of_class(
                "InvalidArgumentError",
                format!("step(): result {r} out of range"),
            )
        })?;
        match &self.inner {
            Inner::Sure(c) => c.step(&k, &o, mv, r),
            Inner::AlmostSure(c) => c.step(&k, &o, mv, r),
        }
        .py()
    }
}

/// The exact solution (core object; see `sensynth.exact.ExactResult`).
#[pyclass(frozen, module = "sensynth._core")]
pub struct ExactResult {
    inner: exact::Exact,
}

#[pymethods]
impl ExactResult {
    /// Sure winning (None when not computed or incomplete).
    #[getter]
    fn sure(&self) -> Option<bool> {
        self.inner.sure
    }
    /// Almost-sure winning (None when not computed or incomplete).
    #[getter]
    fn almost_sure(&self) -> Option<bool> {
        self.inner.almost_sure
    }
    /// Was `almost_sure` inferred from a sure win (objective `both`) rather than computed?
    #[getter]
    fn almost_sure_implied(&self) -> bool {
        self.inner.almost_sure_implied
    }
    /// Could the system sense?
    #[getter]
    fn sensing(&self) -> bool {
        self.inner.options.sensing
    }
    /// Was sensing reduced to observation (every informative sensor read before acting)?
    #[getter]
    fn sensing_reduced(&self) -> bool {
        self.inner.sensing_reduced
    }
    /// Sure-winning computation mode.
    #[getter]
    fn mode(&self) -> &'static str {
        self.inner.options.mode.name()
    }
    /// Knowledge sets explored.
    #[getter]
    fn knowledge_sets(&self) -> u64 {
        self.inner.knowledge_sets
    }
    /// Largest antichain.
    #[getter]
    fn antichain_max(&self) -> u64 {
        self.inner.antichain_max
    }
    /// Did everything requested finish within its budgets?
    #[getter]
    fn complete(&self) -> bool {
        self.inner.complete
    }
    /// Why the run stopped early, if it did.
    #[getter]
    fn stopped(&self) -> Option<String> {
        self.inner.stopped.clone()
    }
    /// Wall-clock seconds.
    #[getter]
    fn time_s(&self) -> f64 {
        self.inner.time_s
    }
    /// The sure-winning controller, if sure winning was computed.
    #[getter]
    fn sure_controller(&self) -> Option<ExactController> {
        self.inner.sure_controller.clone().map(|c| ExactController {
            inner: Inner::Sure(c),
        })
    }
    /// The almost-sure controller, if almost-sure winning was computed.
    #[getter]
    fn almost_sure_controller(&self) -> Option<ExactController> {
        self.inner
            .almost_sure_controller
            .clone()
            .map(|c| ExactController {
                inner: Inner::AlmostSure(c),
            })
    }
}

/// Solve a game exactly (GIL released; `progress(phase, sets, antichain, seconds)` is called
/// about every 200 ms and may return False to stop).
#[pyfunction]
#[pyo3(signature = (game, sensing, objective, mode, max_sets, max_antichain, time_limit, progress = None, reduce_sensing = true))]
#[allow(clippy::too_many_arguments)]
pub fn solve_exact(
    py: Python<'_>,
    game: &Game,
    sensing: bool,
    objective: &str,
    mode: &str,
    max_sets: &Bound<'_, PyAny>,
    max_antichain: &Bound<'_, PyAny>,
    time_limit: Option<f64>,
    progress: Option<Py<PyAny>>,
    reduce_sensing: bool,
) -> PyResult<ExactResult> {
    let objective = Objective::parse(objective).py()?;
    let mode = Mode::parse(mode).py()?;
    let max_sets = natural(max_sets, "solve_exact(): max_sets")?;
    let max_antichain = natural(max_antichain, "solve_exact(): max_antichain")?;
    let time_limit = match time_limit {
        None => None,
        Some(t) if t.is_finite() && t > 0.0 && t < 1e9 => Some(Duration::from_secs_f64(t)),
        Some(t) => {
            return Err(error_of_class(
                "InvalidArgumentError",
                format!("solve_exact(): time_limit must be a positive number of seconds, got {t}"),
            ))
        }
    };
    let opts = Options {
        sensing,
        objective,
        mode,
        max_sets,
        max_antichain,
        time_limit,
        reduce_sensing,
    };
    let g = game.inner.clone();
    let (result, raised) = py.detach(move || {
        let mut raised: Option<PyErr> = None;
        let result = match &progress {
            None => exact::solve_exact(&g, &opts, None),
            Some(cb) => {
                let mut f = |p: &Progress| -> bool {
                    Python::attach(|py| {
                        if let Err(e) = py.check_signals() {
                            raised = Some(e);
                            return false;
                        }
                        match cb.call1(py, (p.phase, p.sets, p.antichain, p.elapsed)) {
                            Ok(r) => !matches!(r.extract::<bool>(py), Ok(false)),
                            Err(e) => {
                                raised = Some(e);
                                false
                            }
                        }
                    })
                };
                exact::solve_exact(&g, &opts, Some(&mut f))
            }
        };
        (result, raised)
    });
    if let Some(e) = raised {
        return Err(e);
    }
    Ok(ExactResult {
        inner: result.py()?,
    })
}
