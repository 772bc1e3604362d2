//! The fuzzers' corpus (`fuzz/corpus/`: the inputs that reached new code in their runs) replayed
//! through the same checks on the stable toolchain: none may panic.

use std::path::Path;

fn replay(target: &str, check: fn(&[u8])) -> usize {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/corpus").join(target);
    let mut count = 0;
    for entry in std::fs::read_dir(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display())) {
        let path = entry.unwrap().path();
        let data = std::fs::read(&path).unwrap();
        let outcome = std::panic::catch_unwind(|| check(&data));
        assert!(outcome.is_ok(), "{} panicked", path.display());
        count += 1;
    }
    count
}

#[test]
fn the_model_json_corpus_replays_without_panic() {
    assert!(replay("model_json", jointload_suite::fuzzing::model_json) > 100);
}

#[test]
fn the_batch_corpus_replays_without_panic() {
    assert!(replay("batch", jointload_suite::fuzzing::batch) > 100);
}
