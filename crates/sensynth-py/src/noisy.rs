//! Bindings of the sensors' error models (noisy and delayed sensors).

use crate::errors::IntoPy;
use crate::game::Game;
use numpy::PyReadonlyArray2;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use sensynth_core::game::sensors::{ErrorModel, Likelihood};
use sensynth_core::Error;
use std::sync::Arc;

/// One sensor's error model as given from Python: rates, or a likelihood table with one row
/// of k probabilities per game state.
#[derive(FromPyObject)]
pub struct ErrorArg {
    #[pyo3(item)]
    false_positive: f64,
    #[pyo3(item)]
    false_negative: f64,
    #[pyo3(item)]
    delay: u32,
    #[pyo3(item)]
    likelihood: Option<Py<PyAny>>,
}

/// The game with one error model per sensor (dicts with `false_positive`, `false_negative`,
/// `delay` and `likelihood`: None or a states × answers float array), validated by the core.
/// Rows of states that read the same truth key must be equal.
#[pyfunction]
pub fn with_sensor_errors(py: Python<'_>, game: &Game, models: Vec<ErrorArg>) -> PyResult<Game> {
    let g = &game.inner;
    let s = &g.sensors;
    let n = g.num_states();
    let mut out = Vec::with_capacity(models.len());
    for (i, m) in models.into_iter().enumerate() {
        let name = s
            .sensors
            .get(i)
            .map_or("?", |x| x.name.as_str())
            .to_string();
        let likelihood = match m.likelihood {
            None => Likelihood::Rates {
                false_positive: m.false_positive,
                false_negative: m.false_negative,
            },
            Some(t) => {
                let arr: PyReadonlyArray2<'_, f64> = t.bind(py).extract().map_err(|_| {
                    Error::invalid(format!(
                        "sensor '{name}': the likelihood table must be a 2-d float array (states × answers)"
                    ))
                })
                .py()?;
                let a = arr.as_array();
                let (rows, k) = a.dim();
                if rows != n {
                    return Err(Error::invalid(format!(
                        "sensor '{name}': the likelihood table has {rows} rows, expected one per state ({n})"
                    )))
                    .py();
                }
                let mut table = vec![f64::NAN; s.num_truth_keys * k];
                for q in 0..n {
                    let key = s.truth_key_of(q as u32);
                    for j in 0..k {
                        let v = a[[q, j]];
                        let slot = &mut table[key * k + j];
                        if slot.is_nan() {
                            *slot = v;
                        } else if *slot != v {
                            return Err(Error::invalid(format!(
                                "sensor '{name}': states sharing truth key {key} (state {q}) have different likelihood rows"
                            )))
                            .py();
                        }
                    }
                }
                // Keys no state reads: any valid row (the answer at such a key never matters).
                for row in table.chunks_mut(k.max(1)) {
                    if row.iter().any(|v| v.is_nan()) {
                        row.fill(0.0);
                        row[0] = 1.0;
                    }
                }
                Likelihood::Table {
                    answers: u32::try_from(k).unwrap_or(u32::MAX),
                    table,
                }
            }
        };
        out.push(ErrorModel {
            likelihood,
            delay: m.delay,
        });
    }
    let sensors = s.with_errors(out).py()?;
    Ok(Game {
        inner: Arc::new(g.with_sensors(sensors)),
    })
}

/// The error model of every sensor: dicts (`false_positive`, `false_negative`, `delay`,
/// `answers`, `table`: None or a keys × answers nested list), or an empty list when every
/// sensor is perfect and answers at once by construction.
#[pyfunction]
pub fn sensor_errors<'py>(py: Python<'py>, game: &Game) -> PyResult<Vec<Bound<'py, PyDict>>> {
    let s = &game.inner.sensors;
    let mut out = Vec::new();
    for e in &s.errors {
        let d = PyDict::new(py);
        d.set_item("delay", e.delay)?;
        d.set_item("answers", e.num_answers())?;
        match &e.likelihood {
            Likelihood::Rates {
                false_positive,
                false_negative,
            } => {
                d.set_item("false_positive", false_positive)?;
                d.set_item("false_negative", false_negative)?;
                d.set_item("table", py.None())?;
            }
            Likelihood::Table { answers, table } => {
                d.set_item("false_positive", py.None())?;
                d.set_item("false_negative", py.None())?;
                let rows: Vec<Vec<f64>> = table
                    .chunks(*answers as usize)
                    .map(<[f64]>::to_vec)
                    .collect();
                d.set_item("table", rows)?;
            }
        }
        out.push(d);
    }
    Ok(out)
}

fn check_sensor(g: &sensynth_core::game::Game, sensor: usize) -> PyResult<()> {
    if sensor >= g.sensors.len() {
        return Err(Error::invalid(format!(
            "sensor index {sensor} out of range ({} sensors)",
            g.sensors.len()
        )))
        .py();
    }
    Ok(())
}

/// The likelihood table of sensor `sensor`: states × answers, P(answer | state).
#[pyfunction]
pub fn sensor_likelihoods<'py>(
    py: Python<'py>,
    game: &Game,
    sensor: usize,
) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
    use numpy::{PyArray1, PyArrayMethods};
    let g = &game.inner;
    check_sensor(g, sensor)?;
    let (n, k) = (g.num_states(), g.sensors.num_answers(sensor));
    let flat: Vec<f64> = (0..n as u32)
        .flat_map(|q| (0..k).map(move |j| (q, j)))
        .map(|(q, j)| g.sensors.likelihood(sensor, q, j))
        .collect();
    PyArray1::from_vec(py, flat).reshape([n, k as usize])
}

/// P(sensor `sensor` answers `answer` | state `state`).
#[pyfunction]
pub fn sensor_likelihood(game: &Game, sensor: usize, state: u32, answer: u32) -> PyResult<f64> {
    let g = &game.inner;
    check_sensor(g, sensor)?;
    if state as usize >= g.num_states() {
        return Err(Error::UnknownState {
            context: "sensor_likelihood()".into(),
            id: i64::from(state),
            num_states: g.num_states(),
        })
        .py();
    }
    Ok(g.sensors.likelihood(sensor, state, answer))
}
