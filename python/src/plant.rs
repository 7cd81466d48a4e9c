//! `vscpid.plant`: the plant models one step at a time.

use numpy::{AllowTypeChange, PyArray1, PyArrayLike1};
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use vscpid_ode::{integrate_rk4, OdeError, OdeSystem};
use vscpid_plant::{
    PaperModel, PaperParams, PaperParamsSpec, Plant, PlantInput, TwoChamberModel, TwoChamberParams,
    TwoChamberSpec,
};

use crate::errors::{all_finite, finite, runtime_error, value_error};
use crate::scenario::dict_to_value;

/// A plant with its input held over one interval (zero-order hold): the ODE RK4 integrates.
struct Held<'a, P> {
    plant: &'a P,
    input: PlantInput,
}

impl<P: Plant<N>, const N: usize> OdeSystem<N> for Held<'_, P> {
    fn rhs(&self, t: f64, x: &[f64; N], dx: &mut [f64; N]) {
        self.plant.derivatives(t, x, &self.input, dx);
    }
}

/// A state vector (numpy array or any sequence of numbers) of `N` components.
type StateArg<'py> = PyArrayLike1<'py, f64, AllowTypeChange>;

fn state<const N: usize>(x: StateArg<'_>) -> PyResult<[f64; N]> {
    let a = x.as_array();
    if a.len() != N {
        return Err(value_error(format!(
            "x has {} components; this model has {N} states",
            a.len()
        )));
    }
    all_finite("x", a.iter())?;
    let mut out = [0.0; N];
    for (o, v) in out.iter_mut().zip(a.iter()) {
        *o = *v;
    }
    Ok(out)
}

/// The held inputs, each checked finite (a `ValueError` naming the argument otherwise).
fn input(
    spool_command_m: f64,
    load_force_n: f64,
    load_force_rate_n_per_s: f64,
) -> PyResult<PlantInput> {
    Ok(PlantInput {
        spool_command_m: finite("spool_command_m", spool_command_m)?,
        load_force_n: finite("load_force_n", load_force_n)?,
        load_force_rate_n_per_s: finite("load_force_rate_n_per_s", load_force_rate_n_per_s)?,
    })
}

fn ode_error(e: OdeError) -> PyErr {
    match e {
        OdeError::NonFinite { .. } => PyRuntimeError::new_err(e.to_string()),
        other => value_error(other),
    }
}

/// Parses keyword arguments into a `*Spec` through serde (unknown keys are errors naming them;
/// missing keys keep their defaults).
fn parse_spec<S: serde::de::DeserializeOwned + Default>(
    kwargs: Option<&Bound<'_, PyDict>>,
) -> PyResult<S> {
    match kwargs {
        None => Ok(S::default()),
        Some(kw) => dict_to_value(kw.as_any())?.try_into().map_err(value_error),
    }
}

macro_rules! plant_class {
    ($rust:ident, $py:literal, $model:ty, $params:ty, $spec:ty, $n:literal, $doc:literal) => {
        #[doc = $doc]
        #[pyclass(name = $py, module = "vscpid.plant", frozen)]
        pub struct $rust {
            model: $model,
            spec: $spec,
        }

        #[pymethods]
        impl $rust {
            #[new]
            #[pyo3(signature = (**spec))]
            fn new(spec: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
                let s: $spec = parse_spec(spec)?;
                let params = <$params>::try_new(s).map_err(value_error)?;
                Ok(Self {
                    model: <$model>::new(params),
                    spec: s,
                })
            }

            /// A short identifier (`paper` or `twochamber`).
            #[getter]
            fn name(&self) -> &'static str {
                Plant::<$n>::name(&self.model)
            }

            /// The names of the state components, in order.
            #[getter]
            fn state_names(&self) -> Vec<&'static str> {
                Plant::<$n>::state_names(&self.model).to_vec()
            }

            /// The parameters (SI units, the scenario's field names), defaults filled in.
            #[getter]
            fn spec<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
                pythonize::pythonize(py, &self.spec).map_err(runtime_error)
            }

            /// `dx/dt` (numpy array) at time `t` (s) and state `x` under the spool command
            /// `spool_command_m` (m, the valve's spool; `> 0` extends), the load force
            /// `load_force_n` (N, positive opposes extension) and its rate (N/s).
            #[pyo3(signature = (t, x, spool_command_m, load_force_n = 0.0, load_force_rate_n_per_s = 0.0))]
            fn derivatives<'py>(
                &self,
                py: Python<'py>,
                t: f64,
                x: StateArg<'py>,
                spool_command_m: f64,
                load_force_n: f64,
                load_force_rate_n_per_s: f64,
            ) -> PyResult<Bound<'py, PyArray1<f64>>> {
                let t = finite("t", t)?;
                let x = state::<$n>(x)?;
                let input = input(spool_command_m, load_force_n, load_force_rate_n_per_s)?;
                let mut dx = [0.0; $n];
                self.model.derivatives(t, &x, &input, &mut dx);
                Ok(PyArray1::from_slice(py, &dx))
            }

            /// The physical outputs at state `x` under the given inputs: a dict with
            /// `position_m`, `velocity_m_s`, `acceleration_m_s2`, `load_pressure_pa`,
            /// `cap_pressure_pa`, `rod_pressure_pa` (Pa, `None` on the paper model) and
            /// `spool_position_m`.
            #[pyo3(signature = (x, spool_command_m = 0.0, load_force_n = 0.0, load_force_rate_n_per_s = 0.0))]
            fn outputs<'py>(
                &self,
                py: Python<'py>,
                x: StateArg<'py>,
                spool_command_m: f64,
                load_force_n: f64,
                load_force_rate_n_per_s: f64,
            ) -> PyResult<Bound<'py, PyDict>> {
                let x = state::<$n>(x)?;
                let input = input(spool_command_m, load_force_n, load_force_rate_n_per_s)?;
                let o = self.model.outputs(&x, &input);
                let d = PyDict::new(py);
                d.set_item("position_m", o.position_m)?;
                d.set_item("velocity_m_s", o.velocity_m_s)?;
                d.set_item("acceleration_m_s2", o.acceleration_m_s2)?;
                d.set_item("load_pressure_pa", o.load_pressure_pa)?;
                d.set_item("cap_pressure_pa", o.cap_pressure_pa)?;
                d.set_item("rod_pressure_pa", o.rod_pressure_pa)?;
                d.set_item("spool_position_m", o.spool_position_m)?;
                Ok(d)
            }

            /// The state at rest at `position_m` (m) holding `load_force_n` (N) with the valve
            /// closed. A non-finite argument raises `ValueError` naming it.
            #[pyo3(signature = (position_m = 0.0, load_force_n = 0.0))]
            fn rest_state<'py>(
                &self,
                py: Python<'py>,
                position_m: f64,
                load_force_n: f64,
            ) -> PyResult<Bound<'py, PyArray1<f64>>> {
                let position_m = finite("position_m", position_m)?;
                let load_force_n = finite("load_force_n", load_force_n)?;
                Ok(PyArray1::from_slice(
                    py,
                    &self.model.rest_state(position_m, load_force_n),
                ))
            }

            /// Integrates one sample: the state after `dt` (s) from `x` at time `t_s`, with the
            /// inputs held (zero-order hold), by `substeps` RK4 steps landing exactly on
            /// `t_s + dt` (the simulator's integrator, `vscpid_ode::integrate_rk4`). Returns a
            /// new numpy array; raises `RuntimeError` when the state becomes non-finite.
            ///
            /// To land on the simulator's sample instants `t_k = k Ts` exactly, pass
            /// `t_s = k * Ts` and `dt = (k + 1) * Ts - k * Ts`.
            #[pyo3(signature = (x, dt, spool_command_m, load_force_n = 0.0, load_force_rate_n_per_s = 0.0, substeps = 1, t_s = 0.0))]
            #[allow(clippy::too_many_arguments)]
            fn step<'py>(
                &self,
                py: Python<'py>,
                x: StateArg<'py>,
                dt: f64,
                spool_command_m: f64,
                load_force_n: f64,
                load_force_rate_n_per_s: f64,
                substeps: usize,
                t_s: f64,
            ) -> PyResult<Bound<'py, PyArray1<f64>>> {
                let mut x = state::<$n>(x)?;
                let dt = finite("dt", dt)?;
                let t_s = finite("t_s", t_s)?;
                let sys = Held {
                    plant: &self.model,
                    input: input(spool_command_m, load_force_n, load_force_rate_n_per_s)?,
                };
                integrate_rk4(&sys, t_s, t_s + dt, substeps, &mut x).map_err(ode_error)?;
                Ok(PyArray1::from_slice(py, &x))
            }

            fn __repr__(&self) -> String {
                format!("{}({:?})", $py, self.spec)
            }
        }
    };
}

plant_class!(
    PyPaperModel,
    "PaperModel",
    PaperModel,
    PaperParams,
    PaperParamsSpec,
    3,
    "The paper's third-order model, eq. (1)-(4): states `[y (m), y' (m/s), y'' (m/s²)]`.\n\n\
     Keywords: the `[plant.paper]` keys, SI units (`supply_pressure_pa`, `cap_area_m2`, \
     `mass_kg`, ...); missing keys take eq. (23)'s values. A bad value raises `ValueError` \
     naming the field, the value and the allowed range."
);
plant_class!(
    PyTwoChamberModel,
    "TwoChamberModel",
    TwoChamberModel,
    TwoChamberParams,
    TwoChamberSpec,
    6,
    "The two-chamber model: states `[y (m), y' (m/s), p1 (Pa), p2 (Pa), xv (m), xv' (m/s)]`.\n\n\
     Keywords: the `[plant.twochamber]` keys, SI units (`stroke_m`, `coulomb_friction_n`, \
     `valve_dynamics`, ...); missing keys take the documented defaults (docs/model.md)."
);
