//! Fuzz the wire decoder: any bytes must decode or fail with a `CodecError`, never panic
//! or allocate without bound (the decoder caps payloads at `codec::MAX_PAYLOAD`).
//! Run: `cargo +nightly fuzz run decode` in `protocol/` (CI only checks that it compiles).
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(msg) = duet_protocol::messages::AnyMessage::decode(data) {
        let again = format!("{msg:?}");
        assert!(!again.is_empty());
    }
});
