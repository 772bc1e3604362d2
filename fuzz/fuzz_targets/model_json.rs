//! Any bytes as a model's JSON: reading never panics, and a model that reads writes back to
//! JSON that reads as the same model.
#![no_main]

use jointload::Chain;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(chain) = serde_json::from_slice::<Chain>(data) {
        let json = serde_json::to_string(&chain).expect("a valid model serialises");
        let back: Chain = serde_json::from_str(&json).expect("its own JSON reads back");
        assert_eq!(back, chain);
    }
});
