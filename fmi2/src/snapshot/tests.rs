use super::*;
use lv_fmu_core::fmu_state::*;

fn snap() -> Snapshot {
    Snapshot {
        magic: STATE_MAGIC,
        token: "{tok}".to_string(),
        state: MachineState::StepComplete,
        interface: Interface::CoSimulation,
        time: 1.5,
        start_time: 0.0,
        stop_time: Some(10.0),
        tolerance: None,
        last_successful_time: 1.5,
        dirty: false,
        reals: vec![1.0, 2.0],
        integers: vec![3],
        booleans: vec![true],
        model_state: vec![4.0, 5.0],
    }
}

#[test]
fn restore_errors_say_whether_the_instance_was_changed() {
    let foreign = RestoreError::ForeignFmu { state_token: "{a}".into(), fmu_token: "{b}".into() };
    assert!(foreign.left_instance_unchanged());
    assert_eq!(foreign.to_string(), "the FMU state belongs to another FMU (token {a}, this FMU is {b})");
    assert!(RestoreError::ShapeMismatch.left_instance_unchanged());
    let refused = RestoreError::ModelRefused("x_dot = NaN".into());
    assert!(!refused.left_instance_unchanged());
    assert_eq!(refused.to_string(), "the model refused the state: x_dot = NaN");
}

#[test]
fn deserialize_round_trips_and_names_what_is_wrong() {
    let s = snap();
    let bytes = s.serialize().unwrap();
    assert_eq!(bytes.len(), s.serialized_len());
    assert_eq!(Snapshot::deserialize(&bytes, "{tok}", (2, 1, 1)).unwrap(), s);
    assert_eq!(
        Snapshot::deserialize(&bytes, "{tok}", (3, 1, 1)).unwrap_err().to_string(),
        "the serialized FMU state has 2 reals, 1 integers, 1 booleans; this FMU has 3, 1, 1"
    );
    assert_eq!(
        Snapshot::deserialize(&bytes, "{other}", (2, 1, 1)).unwrap_err().to_string(),
        "the serialized FMU state belongs to another FMU (token {tok}, this FMU is {other})"
    );
    assert_eq!(
        Snapshot::deserialize(bytes.get(..10).unwrap(), "{tok}", (2, 1, 1)),
        Err(DeserializeError::TooShort { len: 10, min: 75 })
    );
    let mut bad = bytes.clone();
    if let Some(b) = bad.get_mut(20) {
        *b ^= 1;
    }
    assert_eq!(Snapshot::deserialize(&bad, "{tok}", (2, 1, 1)), Err(DeserializeError::Checksum));
    let mut fatal = snap();
    fatal.state = MachineState::Fatal;
    assert_eq!(
        Snapshot::deserialize(&fatal.serialize().unwrap(), "{tok}", (2, 1, 1)).unwrap_err().to_string(),
        "a state saved in state fatal cannot be restored"
    );
}
