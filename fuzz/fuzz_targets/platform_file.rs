//! The platform-file parser and validator on arbitrary text: a validated platform or an error
//! naming the key, never a panic; a validated platform renders and parses back.
#![no_main]

use gyroaid_analysis::platform::{Platform, PlatformFile, render_commented};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let Ok(file) = PlatformFile::from_toml_str(text, None) else { return };
    if let Ok(platform) = Platform::from_file(&file) {
        assert!(platform.sample_rate_hz.is_finite() && platform.sample_rate_hz > 0.0);
        let again = PlatformFile::from_toml_str(&render_commented(&file), None).expect("a rendered file parses");
        assert!(Platform::from_file(&again).is_ok(), "a rendered valid file validates");
        // Whatever validates can drive the filters or is refused with an error.
        if let Ok(noise) = gyroaid_analysis::rate_filter::spec_noise(&platform) {
            for n in noise {
                let spec = gyroaid_analysis::rate_filter::RateFilterSpec::from_settings(
                    &platform.filter,
                    &n,
                    platform.sample_rate_hz,
                );
                // `None`: the platform's filter is a model filter, designed elsewhere.
                if let Some(spec) = spec {
                    let _ = spec.build(platform.sample_rate_hz);
                }
            }
        }
    }
});
