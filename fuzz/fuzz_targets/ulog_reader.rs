//! The ULog reader on arbitrary bytes behind a valid ULog magic: it opens or returns an error,
//! never panics or hangs, and every topic it lists reads into columns as long as its time.
#![no_main]

use gyroaid_logs::{Request, Scaling};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let mut bytes = b"ULog\x01\x12\x35\x01".to_vec();
    bytes.extend_from_slice(data);
    let Ok(log) = gyroaid_logs::from_bytes("fuzz.ulg", bytes) else {
        return;
    };
    let _ = log.describe(8);
    let Ok(topics) = log.topics(0) else { return };
    for t in topics {
        for scaling in [Scaling::Si, Scaling::AsLogged] {
            let request = Request::default().topic(t.id()).scaling(scaling);
            if let Ok(table) = log.read(&request) {
                assert_eq!(table.time_s.len(), t.samples);
                assert!(table.columns.iter().all(|c| c.values.len() == t.samples));
            }
        }
    }
});
