//! The identifiability report names what the data cannot tell.

mod common;

use std::collections::BTreeMap;

use common::*;
use vscpid_identify::{identify, ExcitationKind, FindingKind, IdentifyOptions, Record, Signal};

fn position_only(r: &Record) -> Record {
    let mut r = r.clone();
    r.outputs.retain(|(s, _)| *s == Signal::Position);
    r
}

#[test]
fn bulk_modulus_and_chamber_volume_from_position_alone_are_flagged_as_a_pair() {
    let truth = example("twochamber-dynamic.toml");
    let fit = position_only(&record(&truth, ExcitationKind::Multisine, 5));
    let keys = [
        "plant.twochamber.bulk_modulus_pa",
        "plant.twochamber.cap_volume_m3",
    ];
    let options = IdentifyOptions {
        fit: keys.iter().map(|k| k.to_string()).collect(),
        ..IdentifyOptions::default()
    };
    let id = identify(&truth, &[fit], &[], &options, &|_| {}).unwrap();
    for f in &id.findings {
        eprintln!("{:?}: {}", f.kind, f.message);
    }
    let pair = id
        .findings
        .iter()
        .find(|f| {
            matches!(f.kind, FindingKind::Correlated | FindingKind::Singular)
                && keys.iter().all(|k| f.parameters.iter().any(|p| p == k))
        })
        .expect("the bulk modulus / volume pair is flagged");
    assert!(
        pair.message
            .contains("ratio of bulk modulus to chamber volume"),
        "{}",
        pair.message
    );
}

#[test]
fn a_parameter_the_record_does_not_excite_is_flagged() {
    // No load and no end-stop contact in the record: the end-stop stiffness leaves the
    // residuals unchanged.
    let truth = example("twochamber-dynamic.toml");
    let fit = record(&truth, ExcitationKind::Multisine, 6);
    let options = IdentifyOptions {
        fit: vec![
            "plant.twochamber.bulk_modulus_pa".into(),
            "plant.twochamber.end_stop_stiffness_n_per_m".into(),
        ],
        start: BTreeMap::new(),
        ..IdentifyOptions::default()
    };
    let id = identify(&truth, &[fit], &[], &options, &|_| {}).unwrap();
    let f = id
        .findings
        .iter()
        .find(|f| f.kind == FindingKind::NotExcited)
        .expect("not excited");
    assert_eq!(
        f.parameters,
        vec!["plant.twochamber.end_stop_stiffness_n_per_m".to_string()]
    );
    // Its interval is not printed as a precise number.
    let p = &id.parameters[1];
    assert!(!p.std_error.is_finite(), "{p:?}");
}
