//! The plant side replayed in lockstep (`PlantSide`) retraces the recorded runs bit for bit (as
//! `PlantSide::record` also checks once): so
//! `vscpid bench`'s "plant side alone" times the same states and branches as the batch.

use vscpid_bench::{paper_plant_of, study_plants, two_chamber_plant_of, PlantSide, STUDY_PLANTS};
use vscpid_plant::{PaperLanes, PlantLanes, TwoChamberLanes};
use vscpid_sim::scenario::PlantModelKind;
use vscpid_sim::PreparedScenario;

const L: usize = STUDY_PLANTS;

fn check<B: PlantLanes<N, L>, const N: usize>(
    model: PlantModelKind,
    plant: impl Fn(&PreparedScenario) -> Option<B::Model> + Copy,
) {
    let plants = study_plants(model, 0.2).unwrap();
    for controller in 0..plants[0].controller_count() {
        let runs: [(&PreparedScenario, usize); L] =
            core::array::from_fn(|i| (&plants[i], controller));
        let mut side = PlantSide::<B, N, L>::record(&runs, plant).unwrap();
        let recorded = side.recorded_positions().to_vec();
        let mut replayed = 0;
        side.replay(|k, kinematics| {
            for i in 0..L {
                let (got, want) = (kinematics[0][i], recorded[k][i]);
                assert_eq!(
                    got.to_bits(),
                    want.to_bits(),
                    "{model:?} controller {controller} lane {i} sample {k}: {got:e} vs {want:e}"
                );
            }
            replayed += 1;
        })
        .unwrap();
        assert_eq!(replayed, recorded.len() - 1);
        // Not a trivial trajectory: the plants move, and differently.
        let last = recorded[recorded.len() - 1];
        assert!(last.iter().all(|y| y.abs() > 1e-4), "{last:?}");
        assert!(last[0] != last[L - 1]);
    }
}

#[test]
fn replay_retraces_the_paper_runs_bit_for_bit() {
    check::<PaperLanes<L>, 3>(PlantModelKind::Paper, paper_plant_of);
}

#[test]
fn replay_retraces_the_two_chamber_runs_bit_for_bit() {
    check::<TwoChamberLanes<L>, 6>(PlantModelKind::Twochamber, two_chamber_plant_of);
}

#[test]
fn a_load_during_the_run_is_refused() {
    // 1.5 s of paper-dynamic: its load step at 1 s falls in the run.
    let plants = study_plants(PlantModelKind::Paper, 1.5).unwrap();
    let runs: [(&PreparedScenario, usize); L] = core::array::from_fn(|i| (&plants[i], 0));
    let err = PlantSide::<PaperLanes<L>, 3, L>::record(&runs, paper_plant_of)
        .err()
        .expect("refused");
    assert!(err.contains("load"), "{err}");
}
