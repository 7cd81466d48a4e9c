"""The vscpid FMUs in FMPy (and a second importer, libcosimpy): compliance, agreement with
`vscpid run`, co-simulation of plant + controller, error handling and state rollback."""

import math
import os
import subprocess
import sys
from ctypes import byref

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy import calloc, free
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    fmi2Discard,
    fmi2Error,
)
from fmpy.logging import addLoggerProxy
from fmpy.validation import validate_fmu

from conftest import (
    CONTROLLER_INPUTS,
    CONTROLLER_U,
    LOOP_POSITION,
    PLANT_ACCELERATION,
    PLANT_LOAD,
    PLANT_LOAD_RATE,
    PLANT_POSITION,
    PLANT_SPOOL,
    PLANT_VELOCITY,
)

PARTS = [
    ("plant", "paper", None),
    ("plant", "twochamber", None),
    ("controller", "paper", "VSCPID"),
    ("controller", "paper", "PID"),
    ("controller", "twochamber", "VSPID"),
    ("loop", "paper", "VSCPID"),
    ("loop", "twochamber", "VSCPID"),
]


def slave(path, name="instance", messages=None):
    """Instantiates the FMU at `path`; with a list `messages`, the FMU's log goes into it as
    (status, category, message) through FMPy's logger proxy (it formats the variadic call)."""
    md = read_model_description(path)
    s = FMU2Slave(
        guid=md.guid,
        unzipDirectory=extract(path),
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName=name,
    )
    callbacks = None
    if messages is not None:
        def logger(env, instance, status, category, message):
            messages.append((status, category.decode(), message.decode()))

        callbacks = fmi2CallbackFunctions()
        callbacks.logger = fmi2CallbackLoggerTYPE(logger)
        callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        addLoggerProxy(byref(callbacks))
    s.instantiate(callbacks=callbacks)
    return md, s


def start(s, stop=None):
    s.setupExperiment(startTime=0.0, stopTime=stop)
    s.enterInitializationMode()
    s.exitInitializationMode()


@pytest.mark.parametrize("part,model,controller", PARTS)
def test_fmpy_validate_finds_no_problem(ws, part, model, controller):
    problems = validate_fmu(str(ws.fmu(part, model, controller)))
    assert problems == [], problems


@pytest.mark.parametrize("model", ["paper", "twochamber"])
def test_loop_in_fmpy_equals_vscpid_run(ws, model):
    """`fmpy simulate` (stop time 2 s, output interval 1e-4 s) gives `vscpid run`'s trajectory."""
    result = simulate_fmu(str(ws.fmu("loop", model, "VSCPID")), stop_time=2.0, output_interval=1e-4)
    run = ws.run_csv(model, "VSCPID")
    assert len(result) == len(run["time_s"]) == 20001
    np.testing.assert_allclose(result["time"], run["time_s"], rtol=0, atol=1e-12)
    np.testing.assert_array_equal(result["time_s"], run["time_s"])
    dy = np.max(np.abs(result["position_m"] - run["position_m"]))
    print(f"loop {model} VSCPID in FMPy vs vscpid run, 0-2 s: max |dy| = {dy:.3g} m")
    assert dy <= 1e-9
    # Every other column too (the CSV holds shortest round-trip decimals: bit-exact).
    for name in run:
        np.testing.assert_array_equal(result[name], run[name], err_msg=name)


def test_fmpy_command_line_simulate_matches_vscpid_run(ws, tmp_path):
    """The command a user types: `fmpy simulate loop.fmu --stop-time 2 --output-interval 1e-4`."""
    out = tmp_path / "loop.csv"
    subprocess.run(
        [sys.executable, "-m", "fmpy", "simulate", str(ws.fmu("loop", "paper", "VSCPID")),
         "--stop-time", "2", "--output-interval", "1e-4", "--output-file", str(out)],
        check=True, capture_output=True,
    )
    data = np.genfromtxt(out, delimiter=",", names=True)
    run = ws.run_csv("paper", "VSCPID")
    assert len(data) == len(run["position_m"])
    assert np.max(np.abs(data["position_m"] - run["position_m"])) <= 1e-9


def _matching(value, f, target):
    """The double nearest `value` (within 4 ulps) for which `f` gives `target` exactly, or
    `value` when none does."""
    for k in range(5):
        for sign in (1, -1):
            cand = value
            for _ in range(k):
                cand = math.nextafter(cand, sign * math.inf)
            if f(cand) == target:
                return cand
    return value


def reference(t, run=None, k=None):
    """paper-dynamic's x1d = 0.05 sin(2 pi t) and its derivatives (docs/scenarios.md), in the
    operation order of vscpid_sim::reference. vscpid takes sin and cos from the `libm` crate
    (the same bits on every CPU), Python from the C library: the two differ in the last bit
    at a few instants, so with `run` (the loop's CSV) sin and cos are the doubles nearest
    Python's that give the loop's own reference position and velocity exactly."""
    w = 2.0 * math.pi
    s, c = math.sin(w * t), math.cos(w * t)
    if run is not None:
        s = _matching(s, lambda x: 0.05 * x, run["reference_m"][k])
        c = _matching(c, lambda x: 0.05 * w * x, run["reference_velocity_m_s"][k])
    return [0.05 * s, 0.05 * w * c, -0.05 * w * w * s, -0.05 * w * w * w * c]


def load(t, variant):
    """The scenario's load (force N, rate N/s) at t: paper-dynamic's 2000 N from 1 s on,
    ramped over 1 ms; "constant-load": 2000 N throughout."""
    if variant == "constant-load":
        return 2000.0, 0.0
    if t >= 1.0:
        if t < 1.0 + 1e-3:
            return 2000.0 * (t - 1.0) / 1e-3, 2000.0 / 1e-3
        return 2000.0, 0.0
    return 0.0, 0.0


@pytest.mark.parametrize(
    "model,controller,variant,until_s",
    [
        ("twochamber", "VSCPID", "dynamic", 2.0),
        ("twochamber", "PID", "dynamic", 2.0),
        ("paper", "VSCPID", "constant-load", 2.0),
        # The paper model's eq. (3) takes FL': the loop takes a ramp's kink at the end of an
        # interval from the left (the last RK4 stage of [0.9999, 1] s sees no rate yet), as a
        # master holding the rate from each step's start does.
        ("paper", "VSCPID", "dynamic", 2.0),
        ("paper", "PID", "dynamic", 2.0),
    ],
)
def test_plant_driven_by_controller_reproduces_the_loop(ws, model, controller, variant, until_s):
    """A Gauss-Seidel master: at each sample the controller steps first, its u (mm) is the
    plant's spool command over the step; ideal sensing, the scenario's reference and load held
    with its rate (first-order hold). The grid is t_k = k h with steps t_{k+1} - t_k (as FMPy
    computes them), so each step ends exactly on the loop's next sample instant."""
    _, plant = slave(ws.fmu("plant", model, None, variant), "plant")
    _, ctrl = slave(ws.fmu("controller", model, controller, variant), "controller")
    run = ws.run_csv(model, controller, variant)
    # The plant starts at rest holding the load set before the end of initialization.
    plant.setupExperiment(startTime=0.0)
    plant.enterInitializationMode()
    plant.setReal([PLANT_LOAD], [load(0.0, variant)[0]])
    plant.exitInitializationMode()
    start(ctrl)
    h, n = 1e-4, 20000
    positions, controls = [], []
    for k in range(n + 1):
        t = k * h
        step = (k + 1) * h - t
        f, df = load(t, variant)
        plant.setReal([PLANT_LOAD, PLANT_LOAD_RATE], [f, df])
        y = plant.getReal([PLANT_POSITION, PLANT_VELOCITY, PLANT_ACCELERATION])
        ctrl.setReal(CONTROLLER_INPUTS, reference(t, run, k) + y)
        ctrl.doStep(t, step)
        (u,) = ctrl.getReal([CONTROLLER_U])
        positions.append(y[0])
        controls.append(u)
        if k < n:
            plant.setReal([PLANT_SPOOL], [u * 1e-3])
            plant.doStep(t, step)
    run = ws.run_csv(model, controller, variant)
    m = int(round(until_s / h)) + 1
    err = np.max(np.abs(np.array(positions[:m]) - run["position_m"][:m]))
    assert err <= 1e-9, err
    np.testing.assert_allclose(controls[:m], run["control"][:m], rtol=0, atol=1e-9)
    dy = np.abs(np.array(positions) - run["position_m"])
    print(f"plant+controller {model} {controller} {variant} vs loop: max |dy| = {err:.3g} m "
          f"to {until_s} s, {dy.max():.3g} m over 0-2 s (at {dy.argmax() * h:.4f} s); "
          f"max |du| over 0-2 s = {np.max(np.abs(np.array(controls) - run['control'])):.3g}")
    differ = np.flatnonzero(dy != 0)
    if until_s < 2.0:
        # Where the difference enters: the sample after the step whose last stage saw the ramp.
        assert differ.size and differ[0] == m, differ[:3]
    else:
        assert differ.size == 0, differ[:3]
    for s in (plant, ctrl):
        s.terminate()
        s.freeInstance()


@pytest.mark.parametrize("model,controller", [("paper", "VSCPID"), ("paper", "PID"),
                                              ("twochamber", "VSCPID")])
def test_plant_given_the_load_force_alone_follows_vscpid_run_through_an_ideal_step(
        ws, model, controller):
    """A master that sets only the spool command and the load force (a 2 kN step at 1 s, held
    between communication points; never load_force_rate_n_per_s) gets the trajectory of
    `vscpid run` of the same case (ramp_s = 0) within 1e-7 m: the plant part keeps the load
    pressure continuous across the load's jump."""
    _, plant = slave(ws.fmu("plant", model, None, "ideal-step"), "plant")
    _, ctrl = slave(ws.fmu("controller", model, controller, "ideal-step"), "controller")
    run = ws.run_csv(model, controller, "ideal-step")
    start(plant)
    start(ctrl)
    h, n = 1e-4, 20000
    positions = []
    for k in range(n + 1):
        t = k * h
        step = (k + 1) * h - t
        plant.setReal([PLANT_LOAD], [2000.0 if t >= 1.0 else 0.0])
        y = plant.getReal([PLANT_POSITION, PLANT_VELOCITY, PLANT_ACCELERATION])
        ctrl.setReal(CONTROLLER_INPUTS, reference(t, run, k) + y)
        ctrl.doStep(t, step)
        (u,) = ctrl.getReal([CONTROLLER_U])
        positions.append(y[0])
        if k < n:
            plant.setReal([PLANT_SPOOL], [u * 1e-3])
            plant.doStep(t, step)
    positions = np.array(positions)
    err = np.max(np.abs(positions - run["position_m"]))
    print(f"plant given the load alone, {model} {controller}, ideal 2 kN step: max |dy| = "
          f"{err:.3g} m over 0-2 s")
    assert err <= 1e-7, err
    for s in (plant, ctrl):
        s.terminate()
        s.freeInstance()


MISUSE = r"""
import ctypes, sys
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

path = sys.argv[1]
md = read_model_description(path)
s = FMU2Slave(guid=md.guid, unzipDirectory=extract(path),
              modelIdentifier=md.coSimulation.modelIdentifier, instanceName="misuse")
s.instantiate()
lib = s.dll
c_void_p, c_double, c_int, c_uint, c_size_t = (ctypes.c_void_p, ctypes.c_double, ctypes.c_int,
                                              ctypes.c_uint, ctypes.c_size_t)
lib.fmi2DoStep.argtypes = [c_void_p, c_double, c_double, c_int]
lib.fmi2FreeInstance.argtypes = [c_void_p]
lib.fmi2FreeInstance.restype = None
lib.fmi2GetReal.argtypes = [c_void_p, ctypes.POINTER(c_uint), c_size_t, ctypes.POINTER(c_double)]
lib.fmi2SetFMUstate.argtypes = [c_void_p, c_void_p]
lib.fmi2Reset.argtypes = [c_void_p]
for f in (lib.fmi2DoStep, lib.fmi2GetReal, lib.fmi2SetFMUstate, lib.fmi2Reset):
    f.restype = c_int

def get(c):
    vr = (c_uint * 1)(int(sys.argv[2]))
    out = (c_double * 1)()
    return lib.fmi2GetReal(c, vr, 1, out)

c = s.component
s.setupExperiment(startTime=0.0)
s.enterInitializationMode()
s.exitInitializationMode()
print("live doStep", lib.fmi2DoStep(c, 0.0, 1e-4, 1))
print("foreign state", lib.fmi2SetFMUstate(c, 0x1234))
print("after error doStep", lib.fmi2DoStep(c, 1e-4, 1e-4, 1))
print("after error get", get(c))
print("reset", lib.fmi2Reset(c))
lib.fmi2FreeInstance(c)
print("freed doStep", lib.fmi2DoStep(c, 0.0, 1e-4, 1))
print("freed get", get(c))
lib.fmi2FreeInstance(c)
print("second free returned")
buf = ctypes.create_string_buffer(64)
for name, g in (("garbage", 0xdeadbeef), ("stack", ctypes.addressof(buf))):
    print(name, "doStep", lib.fmi2DoStep(g, 0.0, 1e-4, 1), "reset", lib.fmi2Reset(g))
    lib.fmi2FreeInstance(g)
print("untouched", buf.raw == bytes(64))
"""


@pytest.mark.parametrize("part,model,controller,output", [
    ("plant", "paper", None, PLANT_POSITION), ("loop", "paper", "VSCPID", LOOP_POSITION)])
def test_freed_and_foreign_handles_are_errors_and_nothing_reaches_stderr(
        ws, tmp_path, part, model, controller, output):
    """In a subprocess (a crash would end it): fmi2DoStep and fmi2GetReal on a freed instance,
    a garbage and a stack pointer as fmi2Component give fmi2Error (3); a second
    fmi2FreeInstance returns; a foreign fmi2FMUstate is fmi2Error and leaves the instance in
    the error state (fmi2DoStep refused, fmi2GetReal allowed) until fmi2Reset; the process
    exits 0 and the FMU writes nothing on its stderr: its messages go to the host's logger
    (FMPy's default one prints them on stdout as "[ERROR] ...")."""
    script = tmp_path / "misuse.py"
    script.write_text(MISUSE)
    r = subprocess.run(
        [sys.executable, str(script), str(ws.fmu(part, model, controller)), str(output)],
        capture_output=True, text=True, timeout=120, env={**os.environ, "RUST_BACKTRACE": "1"})
    assert r.returncode == 0, r.stderr
    assert r.stderr == "", r.stderr
    lines = r.stdout.split("\n")[:-1]
    logged = [l for l in lines if l.startswith("[")]
    assert any("fmi2SetFMUstate: FMUstate is not a live state" in l for l in logged), logged
    assert any("fmi2DoStep is not allowed in mode Error" in l for l in logged), logged
    assert [l for l in lines if not l.startswith("[")] == [
        "live doStep 0", "foreign state 3", "after error doStep 3", "after error get 0",
        "reset 0", "freed doStep 3", "freed get 3", "second free returned",
        "garbage doStep 3 reset 3", "stack doStep 3 reset 3", "untouched True",
    ], r.stdout


def refused(call, status, messages, *needles):
    """`call()` fails with `status`, and the last message logged names every needle."""
    before = len(messages)
    with pytest.raises(FMICallException) as e:
        call()
    assert e.value.status == status, e.value
    assert len(messages) > before, "no message was logged"
    level, category, text = messages[-1]
    assert level == status and category == ("logStatusError" if status == fmi2Error else
                                             "logStatusDiscard"), messages[-1]
    for needle in needles:
        assert needle in text, text
    return text


def test_bad_inputs_return_errors_and_the_process_lives(ws):
    """Every refusal is a status and a logged message naming the variable; the process (this
    pytest) goes on, and the instance is usable after fmi2Reset."""
    log = []
    md, plant = slave(ws.fmu("plant"), messages=log)
    start(plant)
    refused(lambda: plant.setReal([PLANT_SPOOL], [float("nan")]), fmi2Error, log,
            "spool_command_m", "NaN", "not finite")
    plant.reset()
    start(plant)
    refused(lambda: plant.setReal([PLANT_LOAD], [float("inf")]), fmi2Error, log,
            "load_force_n", "inf", "not finite")
    plant.reset()
    start(plant)
    refused(lambda: plant.getReal([99999]), fmi2Error, log, "99999")
    # After an error the instance is in the error state; fmi2Reset brings it back.
    plant.reset()
    start(plant)
    plant.setReal([PLANT_SPOOL], [1e-4])
    plant.doStep(0.0, 1e-3)
    assert plant.getReal([PLANT_VELOCITY])[0] > 0.0
    plant.freeInstance()

    # A parameter out of range is reported at fmi2ExitInitializationMode with its key path,
    # value and allowed range.
    md, s = slave(ws.fmu("plant"), messages=log)
    mass = next(v for v in md.modelVariables if v.name == "plant.paper.mass_kg")
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.setReal([mass.valueReference], [-5.0])
    refused(s.exitInitializationMode, fmi2Error, log, "plant.paper.mass_kg", "-5", "> 0")
    s.freeInstance()

    # The loop advances whole controller samples: 1.5 samples is refused; a step past the
    # experiment's stop time is discarded (and fmi2Terminated reported).
    md, loop = slave(ws.fmu("loop", "paper", "VSCPID"), messages=log)
    start(loop)
    refused(lambda: loop.doStep(0.0, 1.5e-4), fmi2Error, log, "communicationStepSize",
            "sample period")
    loop.reset()
    start(loop, stop=1e-3)
    loop.doStep(0.0, 1e-3)
    refused(lambda: loop.doStep(1e-3, 1e-4), fmi2Discard, log, "past the scenario's last sample")
    assert loop.getBooleanStatus(3)  # fmi2Terminated
    loop.freeInstance()

    # A controller gain out of range.
    md, c = slave(ws.fmu("controller", "paper", "VSCPID"), messages=log)
    lam = next(v for v in md.modelVariables if v.name.endswith(".lambda1"))
    c.setupExperiment(startTime=0.0)
    c.enterInitializationMode()
    c.setReal([lam.valueReference], [-1.0])
    refused(c.exitInitializationMode, fmi2Error, log, lam.name, "-1")
    c.freeInstance()


def run_steps(s, outputs, t0, n, h, drive):
    """`n` steps of `h` from `t0`, calling `drive(s, t)` before each; the outputs after each."""
    out = []
    for k in range(n):
        t = t0 + k * h
        drive(s, t)
        s.doStep(t, h)
        out.append(tuple(s.getReal(outputs)))
    return out


@pytest.mark.parametrize("part,model,controller", [
    ("plant", "paper", None), ("plant", "twochamber", None),
    ("controller", "paper", "VSCPID"), ("controller", "paper", "PID"),
    ("loop", "paper", "VSCPID"), ("loop", "twochamber", "VSCPID"),
])
def test_state_rollback_and_serialization_give_identical_results(ws, part, model, controller):
    md, s = slave(ws.fmu(part, model, controller))
    assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate
    outputs = [v.valueReference for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
    start(s)
    h = 1e-4

    def drive(s, t):
        if part == "plant":
            s.setReal([PLANT_SPOOL, PLANT_LOAD], [2e-4 * math.sin(30 * t), 500.0])
        elif part == "controller":
            s.setReal(CONTROLLER_INPUTS, reference(t) + [0.01 * t, 0.01, 0.0])
        # The loop has no inputs.

    run_steps(s, outputs, 0.0, 300, h, drive)
    state = s.getFMUstate()
    serialized = s.serializeFMUstate(state)
    first = run_steps(s, outputs, 300 * h, 200, h, drive)
    assert len(set(first)) > 1, "the outputs change over the steps"
    s.setFMUstate(state)
    again = run_steps(s, outputs, 300 * h, 200, h, drive)
    assert again == first
    restored = s.deSerializeFMUstate(serialized)
    s.setFMUstate(restored)
    third = run_steps(s, outputs, 300 * h, 200, h, drive)
    assert third == first
    s.freeFMUstate(state)
    s.freeFMUstate(restored)
    s.terminate()
    s.freeInstance()


def test_second_importer_libcosimpy_steps_the_loop_and_the_plant(ws):
    """libcosimpy (libcosim's C API) loads the loop FMU and steps it to 0.5 s: the position equals
    `vscpid run`'s; it loads the two-chamber plant FMU, sets its spool command and steps it."""
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    step_ns = 100_000  # 1e-4 s: libcosim counts time in nanoseconds
    execution = CosimExecution.from_step_size(step_size=step_ns)
    index = execution.add_local_slave(
        CosimLocalSlave(fmu_path=str(ws.fmu("loop", "paper", "VSCPID")), instance_name="loop")
    )
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    assert execution.simulate_until(target_time=5000 * step_ns)
    (position,) = observer.last_real_values(slave_index=index, variable_references=[LOOP_POSITION])
    run = ws.run_csv("paper", "VSCPID")
    assert abs(position - run["position_m"][5000]) <= 1e-9

    execution = CosimExecution.from_step_size(step_size=step_ns)
    index = execution.add_local_slave(
        CosimLocalSlave(fmu_path=str(ws.fmu("plant", "twochamber")), instance_name="plant")
    )
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    assert execution.real_initial_value(slave_index=index, variable_reference=PLANT_SPOOL, value=1e-4)
    assert execution.simulate_until(target_time=100 * step_ns)
    (velocity,) = observer.last_real_values(slave_index=index, variable_references=[PLANT_VELOCITY])
    assert velocity > 0.0
