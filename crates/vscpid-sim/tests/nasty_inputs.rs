//! Hostile scenario inputs: every one is rejected, without a panic, by an error that names the
//! offending key (and, for range errors, the value and the allowed range).

use vscpid_sim::*;

fn rejected(text: &str) -> String {
    match Scenario::from_toml_str(text) {
        Ok(s) => panic!("accepted:\n{text}\n{s:?}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn hostile_values_are_rejected_with_the_key_named() {
    let cases: &[(&str, &[&str])] = &[
        ("duration_s = nan", &["duration_s", "NaN", "(0, 3600]"]),
        ("duration_s = inf", &["duration_s", "inf", "(0, 3600]"]),
        ("duration_s = -1.0", &["duration_s", "-1", "(0, 3600]"]),
        ("duration_s = 0.0", &["duration_s", "(0, 3600]"]),
        // 1e400 is not an f64: a TOML error pointing at the line.
        ("duration_s = 1e400", &["line 1"]),
        ("[sample]\nrate_hz = 0.0", &["sample.rate_hz", "[1, 1e6]"]),
        ("[sample]\nrate_hz = -inf", &["sample.rate_hz", "[1, 1e6]"]),
        ("[sample]\nsubsteps = 0", &["sample.substeps", "[1, 1000]"]),
        ("[sample]\nsubsteps = -1", &["substeps", "usize"]),
        (
            "[sample]\nsubsteps = 99999999999999999999",
            &["substeps", "too large"],
        ),
        // 3.6e9 samples: a recording observer would need ~1 TB; rejected before running.
        (
            "duration_s = 3600.0\n[sample]\nrate_hz = 1e6",
            &["sample.rate_hz", "duration_s * rate_hz <= 1e8"],
        ),
        ("controllers = []", &["controllers", "at least one"]),
        ("[[controllers]]\nkind = \"fuzzy\"", &["fuzzy", "pid"]),
        ("[[controllers]]\nkp = 1.0", &["missing field `kind`"]),
        (
            "[[controllers]]\nkind = \"pid\"\nkq = 1.0",
            &["unknown field `kq`"],
        ),
        (
            "[[controllers]]\nkind = \"vscpid\"\nlambda1 = 0.0",
            &["controllers[0].lambda1", "> 0"],
        ),
        (
            "[[controllers]]\nkind = \"vscpid\"\nswitching = \"tanh\"\nswitching_width = 0.0",
            &["controllers[0].switching_width", "> 0"],
        ),
        (
            "[[controllers]]\nkind = \"pid\"\nderivative = \"filtered\"\n\
             derivative_time_constant_s = -1.0",
            &["controllers[0].derivative_time_constant_s", "> 0"],
        ),
        (
            "[plant.paper]\nmass_kg = 0.0",
            &["plant.paper.mass_kg", "> 0"],
        ),
        (
            "[plant.paper]\nrod_side_area_m2 = 3e-3",
            &["plant.paper.rod_side_area_m2", "cap_area_m2"],
        ),
        (
            "[plant.twochamber]\nstroke_m = 1.0",
            &["plant.twochamber.stroke_m", "stroke_m <"],
        ),
        (
            "[plant.twochamber]\ntank_pressure_pa = 7e6",
            &["plant.twochamber.tank_pressure_pa", "pT < ps"],
        ),
        (
            "[plant.twochamber.valve_dynamics]\nkind = \"second_order\"\n\
             natural_frequency_rad_s = 600.0\ndamping_ratio = 0.0",
            &["valve_dynamics.damping_ratio", "> 0"],
        ),
        (
            "[controller]\nmin_u = 5.0\nmax_u = 1.0",
            &["controller.max_u", "min < max"],
        ),
        ("[controller]\nmin_u = nan", &["controller.min_u", "finite"]),
        ("[uncertainty]\nmass = -1.0", &["uncertainty.mass", "> 0"]),
        (
            "[uncertainty]\nsupply_pressure = 0.0",
            &["uncertainty.supply_pressure", "> 0"],
        ),
        (
            "[[disturbance]]\nkind = \"load_step\"\ntime_s = 1.0\nforce_n = inf",
            &["disturbance[0].force_n", "finite"],
        ),
        (
            "[reference]\nkind = \"sinusoid\"\noffset_m = 0.0\namplitude_m = 0.01\n\
             frequency_hz = 1e9\nphase_rad = 0.0",
            &["reference.frequency_hz", "sample.rate_hz / 2"],
        ),
        (
            "[reference]\nkind = \"csv\"\npath = \"/nonexistent/ref.csv\"",
            &["/nonexistent/ref.csv"],
        ),
        ("name = 3", &["name", "string"]),
    ];
    for (text, needles) in cases {
        let e = rejected(text);
        for n in *needles {
            assert!(e.contains(n), "{text:?}: `{n}` not in the error: {e}");
        }
    }
}

fn csv_scenario(name: &str, body: &str) -> (std::path::PathBuf, String) {
    let dir = std::env::temp_dir().join(format!("vscpid-nasty-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("ref.csv");
    std::fs::write(&path, body).unwrap();
    let toml = format!("[reference]\nkind = \"csv\"\npath = \"{}\"", path.display());
    (dir, toml)
}

#[test]
fn bad_reference_tables_are_rejected_with_the_row_named() {
    for (name, body, needles) in [
        (
            "one-row",
            "time_s,position_m\n0,0\n",
            &["at least 2 rows, got 1"][..],
        ),
        ("empty", "time_s,position_m\n", &["got 0"][..]),
        (
            "non-monotone",
            "time_s,position_m\n0,0\n1,0.01\n0.5,0\n",
            &["row 3", "does not increase"][..],
        ),
        (
            "nan",
            "time_s,position_m\n0,0\n1,nan\n",
            &["row 2", "position_m", "not finite"][..],
        ),
        (
            "text",
            "time_s,position_m\n0,0\n1,abc\n",
            &["row 2", "abc"][..],
        ),
        ("header", "t,y\n0,0\n1,1\n", &["time_s,position_m"][..]),
        (
            "too-close",
            "time_s,position_m\n0,0\n1e-300,1\n1,0\n",
            &["row 1", "not finite"][..],
        ),
    ] {
        let (dir, toml) = csv_scenario(name, body);
        let e = rejected(&toml);
        for n in needles {
            assert!(e.contains(n), "{name}: `{n}` not in the error: {e}");
        }
        let _ = std::fs::remove_dir_all(dir);
    }
}

/// A CSV reference is a regular file: a device that never ends and a fifo without a writer are
/// refused at once (no growing buffer, no blocking open), naming `reference.path` and the file;
/// a file that is not a CSV reference is refused without quoting its first line.
#[cfg(unix)]
#[test]
fn csv_references_are_bounded_regular_files_and_their_content_is_not_echoed() {
    let dir = std::env::temp_dir().join(format!("vscpid-nasty-{}-files", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let fifo = dir.join("ref.fifo");
    let _ = std::fs::remove_file(&fifo);
    assert!(std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    let start = std::time::Instant::now();
    for (path, kind) in [
        ("/dev/zero".to_string(), "character device"),
        (fifo.display().to_string(), "fifo"),
        (dir.display().to_string(), "directory"),
    ] {
        let e = rejected(&format!("[reference]\nkind = \"csv\"\npath = \"{path}\""));
        for n in ["reference.path", &path, kind, "not a regular file"] {
            assert!(e.contains(n), "{path}: `{n}` not in the error: {e}");
        }
    }
    assert!(start.elapsed() < std::time::Duration::from_secs(5));
    // Someone's private file: the error says what was expected, not what the file holds.
    let private = dir.join("secret.txt");
    std::fs::write(&private, "root:$6$secret-hash:19000:0:99999:7:::\n").unwrap();
    let e = rejected(&format!(
        "[reference]\nkind = \"csv\"\npath = \"{}\"",
        private.display()
    ));
    assert!(
        e.contains("secret.txt") && e.contains("time_s,position_m"),
        "{e}"
    );
    assert!(!e.contains("secret-hash") && !e.contains("root:"), "{e}");
    let _ = std::fs::remove_dir_all(dir);
}

/// A stream of rows that never ends stops at the row limit instead of growing.
#[test]
fn a_never_ending_table_stops_at_the_row_limit() {
    struct Rows {
        head: &'static [u8],
        row: u64,
        pending: Vec<u8>,
    }
    impl std::io::Read for Rows {
        fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
            if !self.head.is_empty() {
                let n = self.head.len().min(buf.len());
                buf[..n].copy_from_slice(&self.head[..n]);
                self.head = &self.head[n..];
                return Ok(n);
            }
            if self.pending.is_empty() {
                self.pending = format!("{},0\n", self.row).into_bytes();
                self.row += 1;
            }
            let n = self.pending.len().min(buf.len());
            buf[..n].copy_from_slice(&self.pending[..n]);
            self.pending.drain(..n);
            Ok(n)
        }
    }
    let rows = Rows {
        head: b"time_s,position_m\n",
        row: 0,
        pending: Vec::new(),
    };
    let e = vscpid_sim::reference::TableReference::from_csv_reader(std::io::BufReader::new(rows))
        .unwrap_err();
    assert_eq!(
        e,
        vscpid_sim::reference::TableError::TooLong(vscpid_sim::reference::MAX_TABLE_ROWS)
    );
}

#[test]
fn convergence_study_with_absurd_doublings_errors_instead_of_allocating() {
    // 10 kHz · 2^i passes the 1e6 Hz limit at i = 7: the study stops with an error naming the
    // rate instead of reserving `usize::MAX` result slots or shifting past 64 bits.
    let mut s = builtin("paper-static").unwrap();
    s.duration_s = 1e-3;
    let e = convergence_study(&s, usize::MAX).unwrap_err();
    assert!(e.to_string().contains("sample.rate_hz"), "{e}");
}

/// Two controllers with one name, or with names that map to one file stem, are rejected with
/// both entries named by index; distinct names are accepted.
#[test]
fn duplicate_controller_names_are_rejected() {
    let same = "[[controllers]]\nkind = \"pid\"\n[[controllers]]\nkind = \"vscpid\"\n\
                [[controllers]]\nkind = \"pid\"\n";
    let e = rejected(same);
    assert!(
        e.contains("controllers[0]") && e.contains("controllers[2]"),
        "{e}"
    );
    assert!(e.contains("\"PID\"") && e.contains("same name"), "{e}");

    let stems = "[[controllers]]\nkind = \"pid\"\nname = \"My PID\"\n\
                 [[controllers]]\nkind = \"pid\"\nname = \"my/pid\"\n";
    let e = rejected(stems);
    assert!(
        e.contains("controllers[0]") && e.contains("controllers[1]"),
        "{e}"
    );
    assert!(e.contains("\"My PID\"") && e.contains("\"my/pid\""), "{e}");
    assert!(e.contains("file stem `my-pid`"), "{e}");

    // Case alone is not enough either: `PID` and `pid` would both write `pid.csv`.
    let case = "[[controllers]]\nkind = \"pid\"\n[[controllers]]\nkind = \"pid\"\nname = \"pid\"\n";
    assert!(rejected(case).contains("file stem `pid`"));

    let ok = "[[controllers]]\nkind = \"pid\"\n[[controllers]]\nkind = \"pid\"\nname = \"PID2\"\n";
    Scenario::from_toml_str(ok).unwrap();
    assert_eq!(scenario::file_stem("My PID/2"), "my-pid-2");
    assert_eq!(scenario::file_stem("  "), "run");
}

/// The two-chamber plant starts at rest holding the load at `t = 0` with the valve closed: up
/// to `ps A1` (the supply on the cap side, the rod side at tank pressure) it can; beyond, the
/// rest state would need a cap pressure above the supply, and the scenario is refused naming
/// the load and the capacity.
#[test]
fn a_rest_load_beyond_the_supply_capacity_is_refused() {
    let spec = vscpid_plant::TwoChamberSpec::default();
    let capacity = spec.supply_pressure_pa * spec.cap_area_m2;
    let scenario = |force: f64| {
        format!(
            "[plant]\nmodel = \"twochamber\"\n\
             [[disturbance]]\nkind = \"load_step\"\ntime_s = 0.0\nforce_n = {force}\nramp_s = 0.0\n"
        )
    };
    let held = Scenario::from_toml_str(&scenario(0.999 * capacity)).unwrap();
    // Its rest state's pressures, from the plant's own outputs: inside [floor, supply].
    let plant = vscpid_plant::TwoChamberModel::new(
        vscpid_plant::TwoChamberParams::try_new(held.plant.twochamber).unwrap(),
    );
    use vscpid_plant::Plant;
    let x = plant.rest_state(0.0, 0.999 * capacity);
    let out = plant.outputs(&x, &vscpid_plant::PlantInput::default());
    let p1 = out.cap_pressure_pa.unwrap();
    assert!(
        p1 <= spec.supply_pressure_pa && p1 > 0.99 * spec.supply_pressure_pa,
        "{p1}"
    );
    let (_, max) = plant.rest_load_range_n(0.0);
    assert!(
        (max - capacity).abs() < 1e-9 * capacity,
        "{max} vs {capacity}"
    );
    let e = rejected(&scenario(1.001 * capacity));
    for n in [
        "cannot be held at rest",
        &format!("{:.1}", 1.001 * capacity),
        &format!("{capacity:.1}] N"),
        "supply_pressure_pa",
    ] {
        assert!(e.contains(n), "`{n}` not in the error: {e}");
    }
    // The paper model takes the load as an input of its third-order form: no rest pressures.
    let paper = scenario(1.001 * capacity).replace("twochamber", "paper");
    assert!(Scenario::from_toml_str(&paper).is_ok());
}
