//! Dates and times as NWB stores them: ISO 8601 / RFC 3339 text with a UTC offset.

use std::time::{SystemTime, UNIX_EPOCH};

/// The current time in UTC as pynwb writes it: `2024-03-01T09:30:00.123456+00:00`.
pub(crate) fn now_rfc3339() -> String {
    let since = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .unwrap_or_default();
    let seconds = since.as_secs() as i64;
    let (days, of_day) = (seconds.div_euclid(86_400), seconds.rem_euclid(86_400));
    let (year, month, day) = civil_from_days(days);
    format!(
        "{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}.{:06}+00:00",
        of_day / 3600,
        of_day / 60 % 60,
        of_day % 60,
        since.subsec_micros()
    )
}

/// Year, month and day of the `days`-th day after 1970-01-01 (proleptic Gregorian).
fn civil_from_days(days: i64) -> (i64, u32, u32) {
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let month = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    let year = yoe + era * 400 + i64::from(month <= 2);
    (year, month, day)
}

/// Checks an RFC 3339 date-time (`YYYY-MM-DDTHH:MM:SS[.ffffff](Z|+HH:MM|-HH:MM)`) and returns
/// it in the form pynwb writes: `T` between date and time (a lower-case `t` or a space is
/// accepted), `Z` written `+00:00`. `None` when the text is not such a date-time, when the
/// offset is missing, when the fraction has more than 6 digits (Python's `datetime` holds
/// microseconds) or when a field is out of range (second 60, a leap second, included: Python
/// cannot read it).
///
/// ```
/// assert_eq!(
///     export::normalize_rfc3339("2024-03-01T09:30:00Z").as_deref(),
///     Some("2024-03-01T09:30:00+00:00")
/// );
/// assert!(export::normalize_rfc3339("2024-03-01T09:30:00").is_none());
/// ```
pub fn normalize_rfc3339(text: &str) -> Option<String> {
    let b = text.as_bytes();
    let digits = |range: std::ops::Range<usize>| -> Option<u32> {
        let part = b.get(range)?;
        if part.iter().all(u8::is_ascii_digit) {
            std::str::from_utf8(part).ok()?.parse().ok()
        } else {
            None
        }
    };
    let year = digits(0..4)?;
    let month = digits(5..7)?;
    let day = digits(8..10)?;
    let hour = digits(11..13)?;
    let minute = digits(14..16)?;
    let second = digits(17..19)?;
    if b.get(4) != Some(&b'-')
        || b.get(7) != Some(&b'-')
        || !matches!(b.get(10), Some(b'T' | b't' | b' '))
        || b.get(13) != Some(&b':')
        || b.get(16) != Some(&b':')
    {
        return None;
    }
    let leap = (year % 4 == 0 && year % 100 != 0) || year % 400 == 0;
    let month_days = [
        31,
        if leap { 29 } else { 28 },
        31,
        30,
        31,
        30,
        31,
        31,
        30,
        31,
        30,
        31,
    ];
    if !(1..=12).contains(&month)
        || day == 0
        || day > month_days[month as usize - 1]
        || hour > 23
        || minute > 59
        || second > 59
    {
        return None;
    }
    let mut rest = &text[19..];
    let mut fraction = "";
    if let Some(after) = rest.strip_prefix('.') {
        let count = after.bytes().take_while(u8::is_ascii_digit).count();
        if count == 0 || count > 6 {
            return None;
        }
        fraction = &rest[..=count];
        rest = &after[count..];
    }
    let offset = match rest {
        "Z" | "z" => "+00:00".to_string(),
        _ => {
            let o = rest.as_bytes();
            let hours: u32 = rest.get(1..3)?.parse().ok()?;
            let minutes: u32 = rest.get(4..6)?.parse().ok()?;
            if o.len() != 6
                || !matches!(o[0], b'+' | b'-')
                || o[3] != b':'
                || !o[1..3].iter().chain(&o[4..6]).all(u8::is_ascii_digit)
                || hours > 23
                || minutes > 59
            {
                return None;
            }
            rest.to_string()
        }
    };
    Some(format!(
        "{}T{}{fraction}{offset}",
        &text[..10],
        &text[11..19]
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn days_become_dates() {
        assert_eq!(civil_from_days(0), (1970, 1, 1));
        assert_eq!(civil_from_days(19_782), (2024, 2, 29));
        assert_eq!(civil_from_days(-1), (1969, 12, 31));
        assert_eq!(civil_from_days(11_016), (2000, 2, 29));
    }

    #[test]
    fn now_is_a_valid_date_time() {
        let now = now_rfc3339();
        assert_eq!(now.len(), "2024-03-01T09:30:00.123456+00:00".len(), "{now}");
        assert_eq!(normalize_rfc3339(&now).as_deref(), Some(now.as_str()));
    }

    #[test]
    fn date_times_are_checked_and_normalized() {
        for (given, expected) in [
            ("2024-03-01T09:30:00Z", "2024-03-01T09:30:00+00:00"),
            ("2024-03-01t09:30:00z", "2024-03-01T09:30:00+00:00"),
            (
                "2024-03-01 09:30:00.25-05:30",
                "2024-03-01T09:30:00.25-05:30",
            ),
            (
                "2024-02-29T23:59:59.123456+14:00",
                "2024-02-29T23:59:59.123456+14:00",
            ),
        ] {
            assert_eq!(
                normalize_rfc3339(given).as_deref(),
                Some(expected),
                "{given}"
            );
        }
        for bad in [
            "",
            "2024-03-01",
            "2024-03-01T09:30:00",
            "2024-03-01T09:30:00+0100",
            "2024-03-01T09:30:00+01:00 ",
            "2023-02-29T09:30:00Z",
            "2024-13-01T09:30:00Z",
            "2024-03-01T24:00:00Z",
            "2024-03-01T09:30:60Z",
            "2024-03-01T09:30:00.Z",
            "2024-03-01T09:30:00.1234567Z",
            "2024-03-01T09:30:00+24:00",
            "2024-03-01X09:30:00Z",
            "２０２４-03-01T09:30:00Z",
            "2024-03-01T09:30:00+1:000",
        ] {
            assert_eq!(normalize_rfc3339(bad), None, "{bad:?}");
        }
    }
}
