//! The blackbox reader on arbitrary frame bytes behind a real Betaflight header (and on a
//! second log in the same file): it returns a table or an error, never panics or hangs, and
//! every column is as long as the time column.
#![no_main]

use gyroaid_logs::Request;
use libfuzzer_sys::fuzz_target;

const HEADER: &[u8] = b"H Product:Blackbox flight data recorder by Nicholas Sherlock\n\
H Data version:2\n\
H I interval:32\n\
H Field I name:loopIteration,time,axisP[0],rcCommand[3],vbatLatest,gyroADC[0],gyroADC[1],gyroADC[2],accSmooth[0],debug[0],motor[0],motor[1]\n\
H Field I signed:0,0,1,0,0,1,1,1,1,1,0,0\n\
H Field I predictor:0,0,0,4,9,0,0,0,0,0,11,5\n\
H Field I encoding:1,1,0,1,3,0,0,0,0,0,1,0\n\
H Field P predictor:6,2,1,1,1,3,3,3,1,1,3,3\n\
H Field P encoding:9,0,0,8,8,8,8,7,7,7,6,6\n\
H Field S name:flightModeFlags,stateFlags\n\
H Field S signed:0,0\n\
H Field S predictor:0,0\n\
H Field S encoding:1,1\n\
H Field G name:time,GPS_numSat,GPS_coord[0],GPS_coord[1]\n\
H Field G signed:0,0,1,1\n\
H Field G predictor:10,0,7,7\n\
H Field G encoding:1,1,0,0\n\
H Field H name:GPS_home[0],GPS_home[1]\n\
H Field H signed:1,1\n\
H Field H predictor:0,0\n\
H Field H encoding:0,0\n\
H Firmware type:Cleanflight\n\
H Firmware revision:Betaflight 4.4.0\n\
H P interval:1/2\n\
H minthrottle:1070\n\
H gyro_scale:0x3f800000\n\
H motorOutput:158,2047\n\
H acc_1G:2048\n\
H vbatref:420\n";

fuzz_target!(|data: &[u8]| {
    let mut bytes = HEADER.to_vec();
    bytes.extend_from_slice(data);
    bytes.extend_from_slice(HEADER);
    bytes.extend_from_slice(data);
    let Ok(log) = gyroaid_logs::from_bytes("fuzz.bbl", bytes) else {
        return;
    };
    let _ = log.describe(8);
    for i in 0..log.log_count() {
        for topic in ["main", "gps"] {
            if let Ok(table) = log.read(&Request::default().log(i).topic(topic)) {
                let n = table.time_s.len();
                assert!(table.columns.iter().all(|c| c.values.len() == n));
            }
        }
    }
});
