//! See `jointload_suite::fuzzing::model_json`.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| jointload_suite::fuzzing::model_json(data));
