//! One FMU instance as safe Rust: the FMI 2.0 Co-Simulation state machine, the variables, the
//! parts' cores, and state snapshots. The C API (`crate::ffi`) is a thin layer over it.

use std::sync::Arc;

use vscpid_plant::PlantInput;
use vscpid_sim::PreparedScenario;

use crate::config::{FmuConfig, Part};
use crate::controller::ControllerCore;
use crate::log::{CallError, Status};
use crate::looped::LoopCore;
use crate::plant::{self, PlantCore};
use crate::variable::{Access, Causality, Params, Value, VarType};
use crate::vars::VarTable;

/// Where an instance is in the FMI 2.0 Co-Simulation state machine (§4.2.4).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// After `fmi2Instantiate` or `fmi2Reset`.
    Instantiated,
    /// Between `fmi2EnterInitializationMode` and `fmi2ExitInitializationMode`.
    Initialization,
    /// Initialized: steps may be taken.
    StepComplete,
    /// After `fmi2Terminate`.
    Terminated,
    /// After a call returned `fmi2Error`: only reset, free and state restore help.
    Error,
}

/// A part's running model.
#[derive(Clone, Debug)]
pub(crate) enum Core {
    Plant(PlantCore),
    Controller(ControllerCore),
    // Boxed: the stepper with its last record is several times the size of the others.
    Loop(Box<LoopCore>),
}

/// One FMU instance.
#[derive(Clone, Debug)]
pub struct Instance {
    config: Arc<FmuConfig>,
    table: Arc<VarTable>,
    params: Params,
    /// `(vr, value)` of every input.
    inputs: Vec<(u32, f64)>,
    mode: Mode,
    start_time: f64,
    stop_time: Option<f64>,
    time: f64,
    core: Option<Core>,
    terminated: bool,
}

fn bad_mode(call: &str, mode: Mode) -> CallError {
    CallError::error(format!("{call} is not allowed in mode {mode:?}"))
}

impl Instance {
    /// A new instance of `config` (mode [`Mode::Instantiated`], parameters at their start values).
    pub fn new(config: FmuConfig) -> Self {
        let params = config.initial_params();
        let table = VarTable::new(&config, &params);
        let inputs = Self::start_inputs(&table);
        Self {
            config: Arc::new(config),
            table: Arc::new(table),
            params,
            inputs,
            mode: Mode::Instantiated,
            start_time: 0.0,
            stop_time: None,
            time: 0.0,
            core: None,
            terminated: false,
        }
    }

    fn start_inputs(table: &VarTable) -> Vec<(u32, f64)> {
        table
            .vars
            .iter()
            .filter(|v| v.causality == Causality::Input)
            .map(|v| match v.start {
                Some(Value::Real(r)) => (v.vr, r),
                _ => (v.vr, 0.0),
            })
            .collect()
    }

    /// The definition.
    pub fn config(&self) -> &FmuConfig {
        &self.config
    }

    /// The variables.
    pub fn variables(&self) -> &VarTable {
        &self.table
    }

    /// The current mode.
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// The model description (`modelDescription.xml`).
    pub fn model_description(&self) -> String {
        crate::xml::render(&self.config, &self.table)
    }

    /// The current communication point (s).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// `true` once the loop part cannot go on (a step past its end or a blow-up was refused).
    pub fn terminated(&self) -> bool {
        self.terminated
    }

    /// Marks the instance failed after `e` with status `Error` or worse (FMI: the error state).
    fn fail<T>(&mut self, e: CallError) -> Result<T, CallError> {
        if e.status >= Status::Error {
            self.mode = Mode::Error;
        }
        Err(e)
    }

    /// Moves the instance to the FMI error state after a call the C API refused (§2.1.3: from
    /// there only `fmi2Reset`, `fmi2FreeInstance`, a stored state and the get functions help).
    pub fn enter_error_state(&mut self) {
        self.mode = Mode::Error;
    }

    /// `fmi2SetupExperiment`: the start time and, for the loop, the run length (`stopTime`
    /// sets `duration_s`).
    ///
    /// # Errors
    /// Outside [`Mode::Instantiated`]; a non-finite start time; the loop: a start time other
    /// than 0.
    pub fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> Result<(), CallError> {
        if self.mode != Mode::Instantiated {
            return self.fail(bad_mode("fmi2SetupExperiment", self.mode));
        }
        if !start.is_finite() {
            return self.fail(CallError::error(format!(
                "fmi2SetupExperiment: startTime = {start} is not finite"
            )));
        }
        if self.config.part == Part::Loop && start != 0.0 {
            return self.fail(CallError::error(format!(
                "fmi2SetupExperiment: startTime = {start} (allowed: 0, the scenario's t = 0)"
            )));
        }
        if let Some(stop) = stop {
            if !(stop.is_finite() && stop > start) {
                return self.fail(CallError::error(format!(
                    "fmi2SetupExperiment: stopTime = {stop} (allowed: finite and > startTime = \
                     {start})"
                )));
            }
        }
        self.start_time = start;
        self.time = start;
        self.stop_time = stop;
        Ok(())
    }

    /// `fmi2EnterInitializationMode`.
    ///
    /// # Errors
    /// Outside [`Mode::Instantiated`].
    pub fn enter_initialization(&mut self) -> Result<(), CallError> {
        if self.mode != Mode::Instantiated {
            return self.fail(bad_mode("fmi2EnterInitializationMode", self.mode));
        }
        self.mode = Mode::Initialization;
        Ok(())
    }

    /// `fmi2ExitInitializationMode`: checks every parameter (the scenario's validation: key
    /// path, value, allowed range) and builds the part.
    ///
    /// # Errors
    /// Outside [`Mode::Initialization`]; an invalid parameter.
    pub fn exit_initialization(&mut self) -> Result<(), CallError> {
        if self.mode != Mode::Initialization {
            return self.fail(bad_mode("fmi2ExitInitializationMode", self.mode));
        }
        if let Err(e) = self.ensure_core() {
            return self.fail(e);
        }
        self.mode = Mode::StepComplete;
        Ok(())
    }

    fn input(&self, vr: u32) -> f64 {
        self.inputs
            .iter()
            .find(|(v, _)| *v == vr)
            .map_or(0.0, |(_, x)| *x)
    }

    fn plant_input(&self) -> PlantInput {
        plant::plant_input(|vr| self.input(vr))
    }

    fn controller_inputs(&self) -> [f64; 7] {
        let mut x = [0.0; 7];
        for (i, slot) in x.iter_mut().enumerate() {
            *slot = self.input(crate::controller::controller_vr::FIRST_INPUT + i as u32);
        }
        x
    }

    /// The scenario the parameters describe, for the controller and loop parts (with the
    /// experiment's stop time as `duration_s`), validated.
    fn checked_scenario(&self) -> Result<vscpid_sim::Scenario, CallError> {
        let mut s = self.params.scenario.clone();
        if let (Part::Loop, Some(stop)) = (self.config.part, self.stop_time) {
            s.duration_s = stop;
        }
        s.validate()
            .map_err(|e| CallError::error(format!("invalid parameter: {e}")))?;
        Ok(s)
    }

    /// Builds the part from the parameters (and, for the plant, the initial load) if not yet
    /// built.
    fn ensure_core(&mut self) -> Result<(), CallError> {
        if self.core.is_some() {
            return Ok(());
        }
        let core = match self.config.part {
            Part::Plant => {
                if !(1..=1000).contains(&self.params.plant_substeps) {
                    return Err(CallError::error(format!(
                        "invalid parameter: rk4_substeps_per_step = {} is out of range \
                         (allowed: in [1, 1000])",
                        self.params.plant_substeps
                    )));
                }
                Core::Plant(
                    PlantCore::build(&self.params, &self.plant_input())
                        .map_err(|e| CallError::error(format!("invalid parameter: {e}")))?,
                )
            }
            Part::Controller => {
                let s = self.checked_scenario()?;
                let law = s
                    .build_law(self.params.controller)
                    .map_err(|e| CallError::error(format!("invalid parameter: {e}")))?;
                Core::Controller(ControllerCore::new(law))
            }
            Part::Loop => {
                let s = self.checked_scenario()?;
                let prepared = PreparedScenario::new(&s)
                    .map_err(|e| CallError::error(format!("invalid parameter: {e}")))?;
                Core::Loop(Box::new(LoopCore::new(
                    Arc::new(prepared),
                    self.params.controller,
                )?))
            }
        };
        self.core = Some(core);
        Ok(())
    }

    /// `fmi2Reset`: back to [`Mode::Instantiated`] with every variable at its start value.
    pub fn reset(&mut self) {
        self.params = self.config.initial_params();
        self.inputs = Self::start_inputs(&self.table);
        self.mode = Mode::Instantiated;
        self.start_time = 0.0;
        self.stop_time = None;
        self.time = 0.0;
        self.core = None;
        self.terminated = false;
    }

    /// `fmi2Terminate`.
    ///
    /// # Errors
    /// Outside [`Mode::StepComplete`].
    pub fn terminate(&mut self) -> Result<(), CallError> {
        if self.mode != Mode::StepComplete {
            return self.fail(bad_mode("fmi2Terminate", self.mode));
        }
        self.mode = Mode::Terminated;
        Ok(())
    }

    fn variable(
        &self,
        vr: u32,
        want: &str,
    ) -> Result<(usize, crate::variable::Variable), CallError> {
        let (i, v) = self
            .table
            .get(vr)
            .ok_or_else(|| CallError::error(format!("no variable has value reference {vr}")))?;
        let ok = matches!(
            (want, v.ty),
            ("Real", VarType::Real { .. })
                | ("Integer", VarType::Integer { .. } | VarType::Enumeration(_))
                | ("Boolean", VarType::Boolean)
        );
        if !ok {
            return Err(CallError::error(format!(
                "variable {} (value reference {vr}) is not of type {want}",
                v.name
            )));
        }
        Ok((i, v.clone()))
    }

    /// Sets variable `vr` to `value` (`fmi2SetReal`/`Integer`/`Boolean`).
    ///
    /// # Errors
    /// An unknown value reference or wrong type; an output; a parameter after initialization;
    /// a non-finite input; an integer or enumeration value out of range.
    pub fn set(&mut self, vr: u32, value: Value) -> Result<(), CallError> {
        let want = match value {
            Value::Real(_) => "Real",
            Value::Integer(_) => "Integer",
            Value::Boolean(_) => "Boolean",
        };
        let r = self.set_inner(vr, value, want);
        match r {
            Ok(()) => Ok(()),
            Err(e) => self.fail(e),
        }
    }

    fn set_inner(&mut self, vr: u32, value: Value, want: &str) -> Result<(), CallError> {
        if matches!(self.mode, Mode::Terminated | Mode::Error) {
            return Err(bad_mode("fmi2Set*", self.mode));
        }
        let (index, var) = self.variable(vr, want)?;
        match var.causality {
            Causality::Output => Err(CallError::error(format!(
                "{} is an output and cannot be set",
                var.name
            ))),
            Causality::Input => {
                let Value::Real(x) = value else {
                    return Err(CallError::error(format!("{} is Real", var.name)));
                };
                if !x.is_finite() {
                    return Err(CallError::error(format!(
                        "input {} = {x} is not finite (allowed: finite)",
                        var.name
                    )));
                }
                if let Some(slot) = self.inputs.iter_mut().find(|(v, _)| *v == vr) {
                    slot.1 = x;
                }
                if self.mode != Mode::StepComplete {
                    // The initial state may depend on it (the plant at rest under its load).
                    self.core = None;
                }
                Ok(())
            }
            Causality::Parameter => {
                if !matches!(self.mode, Mode::Instantiated | Mode::Initialization) {
                    return Err(CallError::error(format!(
                        "parameter {} has variability \"fixed\": it can only be set before \
                         fmi2ExitInitializationMode",
                        var.name
                    )));
                }
                let access = self
                    .table
                    .access(index)
                    .ok_or_else(|| CallError::error(format!("{} cannot be set", var.name)))?;
                let p = &mut self.params;
                let missing = || CallError::error(format!("{} does not apply", var.name));
                match (access, value) {
                    (Access::Real(f), Value::Real(x)) => *f(p).ok_or_else(missing)? = x,
                    (Access::Bool(f), Value::Boolean(b)) => *f(p).ok_or_else(missing)? = b,
                    (Access::Count(f), Value::Integer(n)) => {
                        let (min, max) = match var.ty {
                            VarType::Integer { min, max } => (min, max),
                            _ => (1, i32::MAX),
                        };
                        if n < min || n > max {
                            return Err(CallError::error(format!(
                                "invalid parameter: {} = {n} is out of range (allowed: in \
                                 [{min}, {max}])",
                                var.name
                            )));
                        }
                        *f(p).ok_or_else(missing)? = n as usize;
                    }
                    (Access::Enum(f), Value::Integer(n)) => {
                        let VarType::Enumeration(t) = var.ty else {
                            return Err(missing());
                        };
                        if !t.items.iter().any(|(_, v, _)| *v == n) {
                            let allowed: Vec<String> = t
                                .items
                                .iter()
                                .map(|(name, v, _)| format!("{v} = {name}"))
                                .collect();
                            return Err(CallError::error(format!(
                                "invalid parameter: {} = {n} is out of range (allowed: {})",
                                var.name,
                                allowed.join(", ")
                            )));
                        }
                        f(p, Some(n)).ok_or_else(missing)?;
                    }
                    _ => return Err(missing()),
                }
                self.core = None;
                Ok(())
            }
        }
    }

    /// Reads variable `vr` (`fmi2GetReal`/`Integer`/`Boolean`; `want` is the type name).
    ///
    /// # Errors
    /// An unknown value reference or wrong type; an output read before initialization (or in
    /// initialization with invalid parameters).
    pub fn get(&mut self, vr: u32, want: &str) -> Result<Value, CallError> {
        match self.get_inner(vr, want) {
            Ok(v) => Ok(v),
            Err(e) => self.fail(e),
        }
    }

    fn get_inner(&mut self, vr: u32, want: &str) -> Result<Value, CallError> {
        let (index, var) = self.variable(vr, want)?;
        match var.causality {
            Causality::Parameter => {
                let access = self
                    .table
                    .access(index)
                    .ok_or_else(|| CallError::error(format!("{} cannot be read", var.name)))?;
                access
                    .get(&mut self.params)
                    .ok_or_else(|| CallError::error(format!("{} does not apply", var.name)))
            }
            Causality::Input => Ok(Value::Real(self.input(vr))),
            Causality::Output => {
                if self.mode == Mode::Instantiated {
                    return Err(CallError::error(format!(
                        "output {} is only defined from fmi2EnterInitializationMode on",
                        var.name
                    )));
                }
                if self.mode == Mode::Initialization {
                    self.ensure_core()?;
                }
                let input = self.plant_input();
                let value = match &self.core {
                    Some(Core::Plant(p)) => plant::output_value(&p.outputs(&input), vr),
                    Some(Core::Controller(c)) => c.output_value(vr),
                    Some(Core::Loop(l)) => l.output_value(vr),
                    None => None,
                };
                value.ok_or_else(|| CallError::error(format!("{} is not available", var.name)))
            }
        }
    }

    /// `fmi2DoStep(t, h)`.
    ///
    /// # Errors
    /// Outside [`Mode::StepComplete`]; `t` not the current communication point; `h` not
    /// finite and positive (the loop: not a multiple of the sample period or past the end,
    /// `Discard`); a plant blow-up (`Discard`, the step is not taken).
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<(), CallError> {
        if self.mode != Mode::StepComplete {
            return self.fail(bad_mode("fmi2DoStep", self.mode));
        }
        if !(t.is_finite() && h.is_finite() && h > 0.0) {
            return self.fail(CallError::error(format!(
                "fmi2DoStep: currentCommunicationPoint = {t}, communicationStepSize = {h} \
                 (allowed: finite, step > 0)"
            )));
        }
        let tol = 1e-9 * t.abs().max(h).max(1e-300) + 1e-12 * h;
        if self.config.part != Part::Loop && (t - self.time).abs() > tol.max(1e-9 * h) {
            return self.fail(CallError::error(format!(
                "fmi2DoStep: currentCommunicationPoint = {t} s is not the FMU's time {} s",
                self.time
            )));
        }
        let input = self.plant_input();
        let inputs7 = self.controller_inputs();
        let substeps = self.params.plant_substeps;
        let r = match &mut self.core {
            Some(Core::Plant(p)) => p.step(t, h, substeps, &input),
            Some(Core::Controller(c)) => {
                c.update(&inputs7, h);
                Ok(())
            }
            Some(Core::Loop(l)) => l.step(t, h),
            None => Err(CallError::error("fmi2DoStep: the FMU is not initialized")),
        };
        match r {
            Ok(()) => {
                self.time = t + h;
                Ok(())
            }
            Err(e) => {
                if e.status == Status::Discard {
                    self.terminated = true;
                }
                self.fail(e)
            }
        }
    }

    /// Restores `snapshot` (`fmi2SetFMUstate`; also the way out of [`Mode::Error`]).
    ///
    /// # Errors
    /// A snapshot of another FMU (the instance is then in [`Mode::Error`]).
    pub fn restore(&mut self, snapshot: &Instance) -> Result<(), CallError> {
        if snapshot.config.guid() != self.config.guid() {
            return self.fail(CallError::error(
                "fmi2SetFMUstate: the state belongs to another FMU",
            ));
        }
        *self = snapshot.clone();
        Ok(())
    }
}

// Serialization (`fmi2SerializeFMUstate`): the mode, times, every parameter and input value and
// the core's state; a controller replays its updates, the loop its samples (both deterministic,
// so the restored instance is bit-identical to the serialized one).

const MAGIC: &[u8; 8] = b"VSCPIDS2";

struct Writer(Vec<u8>);

impl Writer {
    fn f64(&mut self, x: f64) {
        self.0.extend_from_slice(&x.to_le_bytes());
    }
    fn u64(&mut self, x: u64) {
        self.0.extend_from_slice(&x.to_le_bytes());
    }
}

struct Reader<'a>(&'a [u8]);

impl Reader<'_> {
    fn take(&mut self, n: usize) -> Result<&[u8], CallError> {
        if self.0.len() < n {
            return Err(CallError::error(
                "fmi2DeSerializeFMUstate: the state is truncated",
            ));
        }
        let (a, b) = self.0.split_at(n);
        self.0 = b;
        Ok(a)
    }
    fn f64(&mut self) -> Result<f64, CallError> {
        let b = self.take(8)?;
        Ok(f64::from_le_bytes(b.try_into().unwrap_or([0; 8])))
    }
    fn u64(&mut self) -> Result<u64, CallError> {
        let b = self.take(8)?;
        Ok(u64::from_le_bytes(b.try_into().unwrap_or([0; 8])))
    }
}

fn mode_code(m: Mode) -> u64 {
    match m {
        Mode::Instantiated => 0,
        Mode::Initialization => 1,
        Mode::StepComplete => 2,
        Mode::Terminated => 3,
        Mode::Error => 4,
    }
}

impl Instance {
    /// The serialized form of this instance's state.
    pub fn serialize(&self) -> Vec<u8> {
        let mut w = Writer(Vec::with_capacity(1024));
        w.0.extend_from_slice(MAGIC);
        let guid = self.config.guid();
        w.u64(guid.len() as u64);
        w.0.extend_from_slice(guid.as_bytes());
        w.u64(mode_code(self.mode));
        w.f64(self.start_time);
        w.f64(self.stop_time.unwrap_or(f64::NAN));
        w.f64(self.time);
        w.u64(u64::from(self.terminated));
        let mut p = self.params.clone();
        let params: Vec<(u32, f64)> = self
            .table
            .parameters()
            .filter_map(|(i, v)| {
                let value = self.table.access(i)?.get(&mut p)?;
                Some((
                    v.vr,
                    match value {
                        Value::Real(x) => x,
                        Value::Integer(n) => f64::from(n),
                        Value::Boolean(b) => f64::from(u8::from(b)),
                    },
                ))
            })
            .collect();
        for list in [&params, &self.inputs] {
            w.u64(list.len() as u64);
            for (vr, x) in list.iter() {
                w.u64(u64::from(*vr));
                w.f64(*x);
            }
        }
        match &self.core {
            None => w.u64(0),
            Some(Core::Plant(c)) => {
                w.u64(1);
                let state = c.state();
                w.u64(state.len() as u64);
                for x in state {
                    w.f64(x);
                }
            }
            Some(Core::Controller(c)) => {
                w.u64(2);
                w.u64(c.history.len() as u64);
                for (x, dt) in &c.history {
                    for v in x {
                        w.f64(*v);
                    }
                    w.f64(*dt);
                }
            }
            Some(Core::Loop(l)) => {
                w.u64(3);
                w.u64(l.samples_taken());
            }
        }
        w.0
    }

    /// An instance of `config` in the state `bytes` (from [`Instance::serialize`]).
    ///
    /// # Errors
    /// Bytes of another FMU or malformed bytes.
    pub fn deserialize(
        config: &Arc<FmuConfig>,
        table: &Arc<VarTable>,
        bytes: &[u8],
    ) -> Result<Self, CallError> {
        let mut r = Reader(bytes);
        if r.take(8)? != MAGIC {
            return Err(CallError::error(
                "fmi2DeSerializeFMUstate: not a vscpid FMU state",
            ));
        }
        let n = r.u64()? as usize;
        let guid = r.take(n.min(256))?.to_vec();
        if guid != config.guid().as_bytes() {
            return Err(CallError::error(
                "fmi2DeSerializeFMUstate: the state belongs to another FMU",
            ));
        }
        let mut inst = Self {
            config: Arc::clone(config),
            table: Arc::clone(table),
            params: config.initial_params(),
            inputs: Self::start_inputs(table),
            mode: Mode::Instantiated,
            start_time: 0.0,
            stop_time: None,
            time: 0.0,
            core: None,
            terminated: false,
        };
        let mode = r.u64()?;
        inst.start_time = r.f64()?;
        let stop = r.f64()?;
        inst.stop_time = (!stop.is_nan()).then_some(stop);
        let time = r.f64()?;
        let terminated = r.u64()? != 0;
        for pass in 0..2 {
            let count = r.u64()? as usize;
            for _ in 0..count.min(100_000) {
                let vr = u32::try_from(r.u64()?).unwrap_or(u32::MAX);
                let x = r.f64()?;
                let (_, v) = inst.variable_any(vr)?;
                let value = match v.ty {
                    VarType::Real { .. } => Value::Real(x),
                    VarType::Boolean => Value::Boolean(x != 0.0),
                    _ => Value::Integer(x as i32),
                };
                if pass == 0 {
                    inst.set_inner(vr, value, type_name(value))?;
                } else if let Some(slot) = inst.inputs.iter_mut().find(|(v, _)| *v == vr) {
                    slot.1 = x;
                }
            }
        }
        let core = r.u64()?;
        if core != 0 {
            inst.mode = Mode::Initialization;
            inst.ensure_core()?;
        }
        match (core, &mut inst.core) {
            (0, _) => {}
            (1, Some(Core::Plant(c))) => {
                let n = r.u64()? as usize;
                let mut x = Vec::with_capacity(n.min(16));
                for _ in 0..n.min(16) {
                    x.push(r.f64()?);
                }
                if !c.set_state(&x) {
                    return Err(CallError::error(
                        "fmi2DeSerializeFMUstate: wrong state size",
                    ));
                }
            }
            (2, Some(Core::Controller(c))) => {
                let n = r.u64()? as usize;
                for _ in 0..n {
                    let mut x = [0.0; 7];
                    for v in &mut x {
                        *v = r.f64()?;
                    }
                    let dt = r.f64()?;
                    c.update(&x, dt);
                }
            }
            (3, Some(Core::Loop(l))) => {
                let n = r.u64()?;
                l.advance_to(n)?;
            }
            _ => return Err(CallError::error("fmi2DeSerializeFMUstate: malformed state")),
        }
        inst.mode = match mode {
            0 => Mode::Instantiated,
            1 => Mode::Initialization,
            2 => Mode::StepComplete,
            3 => Mode::Terminated,
            _ => Mode::Error,
        };
        inst.time = time;
        inst.terminated = terminated;
        Ok(inst)
    }

    fn variable_any(&self, vr: u32) -> Result<(usize, crate::variable::Variable), CallError> {
        self.table
            .get(vr)
            .map(|(i, v)| (i, v.clone()))
            .ok_or_else(|| CallError::error(format!("no variable has value reference {vr}")))
    }

    /// The shared definition and variable table (for [`Instance::deserialize`]).
    pub fn shared(&self) -> (Arc<FmuConfig>, Arc<VarTable>) {
        (Arc::clone(&self.config), Arc::clone(&self.table))
    }
}

fn type_name(v: Value) -> &'static str {
    match v {
        Value::Real(_) => "Real",
        Value::Integer(_) => "Integer",
        Value::Boolean(_) => "Boolean",
    }
}
