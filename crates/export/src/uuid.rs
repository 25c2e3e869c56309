//! Random (version 4) UUIDs, the `object_id` of every typed NWB object.

/// A fresh random UUID, lower-case and hyphenated (`xxxxxxxx-xxxx-4xxx-yxxx-xxxxxxxxxxxx`).
pub(crate) fn uuid4() -> Result<String, getrandom::Error> {
    let mut bytes = [0u8; 16];
    getrandom::getrandom(&mut bytes)?;
    Ok(format_uuid4(bytes))
}

/// The version-4 UUID of 16 random bytes: version and variant bits set, RFC 4122 layout.
pub(crate) fn format_uuid4(mut bytes: [u8; 16]) -> String {
    bytes[6] = (bytes[6] & 0x0f) | 0x40;
    bytes[8] = (bytes[8] & 0x3f) | 0x80;
    let hex: String = bytes.iter().map(|b| format!("{b:02x}")).collect();
    format!(
        "{}-{}-{}-{}-{}",
        &hex[0..8],
        &hex[8..12],
        &hex[12..16],
        &hex[16..20],
        &hex[20..32]
    )
}

/// True when `text` is a lower-case hyphenated version-4 UUID of the RFC 4122 variant.
#[cfg(test)]
pub(crate) fn is_uuid4(text: &str) -> bool {
    let bytes = text.as_bytes();
    text.len() == 36
        && text.char_indices().all(|(i, c)| {
            if [8, 13, 18, 23].contains(&i) {
                c == '-'
            } else {
                c.is_ascii_digit() || ('a'..='f').contains(&c)
            }
        })
        && bytes[14] == b'4'
        && matches!(bytes[19], b'8' | b'9' | b'a' | b'b')
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uuids_are_version_4_and_differ() {
        assert_eq!(
            format_uuid4([0xff; 16]),
            "ffffffff-ffff-4fff-bfff-ffffffffffff"
        );
        assert_eq!(
            format_uuid4([0; 16]),
            "00000000-0000-4000-8000-000000000000"
        );
        let (a, b) = (uuid4().unwrap(), uuid4().unwrap());
        assert!(is_uuid4(&a) && is_uuid4(&b), "{a} {b}");
        assert_ne!(a, b);
        assert!(!is_uuid4("00000000-0000-1000-8000-000000000000"));
    }
}
