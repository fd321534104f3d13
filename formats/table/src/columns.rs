//! Column-name heuristics: what a header cell names (a sensor's coordinate, the time, the
//! sensor id of a long table, …). Pure and allocation-free, so the sniffer can use it.

/// A value channel of a sensor.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Channel {
    /// `x`, `y`, `z`: a position, or a quaternion's vector part next to a `w` (LIBERTY logs).
    X,
    Y,
    Z,
    /// A bare `w`: a quaternion's scalar part.
    W,
    /// `qw qx qy qz` or `q0 q1 q2 q3` (scalar first).
    Qw,
    Qx,
    Qy,
    Qz,
    /// The first, second and third Euler angle (`az el ro`, `yaw pitch roll`, `a e r`).
    Az,
    El,
    Ro,
    /// A per-sensor validity flag (`S1_valid`).
    Valid,
}

/// What a prefix word says a column group is (`loc1_x` is a position, `quat1_w` a quaternion).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Role {
    Plain,
    Position,
    Quaternion,
    Euler,
}

/// The unit of a time column.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum TimeUnit {
    Seconds,
    Millis,
}

/// What a header cell names.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Column<'a> {
    Time(TimeUnit),
    Frame,
    /// The sensor id of a long table.
    Sensor,
    /// A whole-row validity flag.
    Valid,
    /// A known column that carries nothing kokkaku uses (quality, button, subject).
    Ignored,
    /// A sensor's value; `sensor` is empty in a long table.
    Value {
        sensor: &'a str,
        role: Role,
        channel: Channel,
    },
    Unknown,
}

const SEPARATORS: [char; 5] = ['_', '.', ':', '-', ' '];

/// A header cell without quotes and blanks, and the unit hint in a trailing `(mm)` or `[cm]`.
pub(crate) fn clean(raw: &str) -> (&str, Option<&str>) {
    let t = raw.trim().trim_matches('"').trim_matches('\'').trim();
    for (open, close) in [('(', ')'), ('[', ']')] {
        if let Some(body) = t.strip_suffix(close)
            && let Some(i) = body.rfind(open)
        {
            let name = body[..i].trim();
            if !name.is_empty() {
                return (name, Some(body[i + 1..].trim()));
            }
        }
    }
    // `x_m`, `y_mm`: a position channel with its unit after a separator, as kokkaku's own
    // labelled CSV (`x_m,y_m,z_m`) names them. Only for the bare `x`, `y`, `z` words, so
    // `x_1` (sensor 1's x) stays a sensor key; a sensor named by a unit word needs the
    // `S…` or `loc…` forms.
    if let Some(i) = t.rfind(SEPARATORS)
        && matches!(
            channel_word(&t[..i]),
            Some(Channel::X | Channel::Y | Channel::Z)
        )
        && crate::dialect::unit(&t[i + 1..]).is_some()
    {
        return (&t[..i], Some(&t[i + 1..]));
    }
    (t, None)
}

fn is(a: &str, words: &[&str]) -> bool {
    words.iter().any(|w| w.eq_ignore_ascii_case(a))
}

/// The channel a word names, if any.
pub(crate) fn channel_word(w: &str) -> Option<Channel> {
    const WORDS: &[(&[&str], Channel)] = &[
        (&["x"], Channel::X),
        (&["y"], Channel::Y),
        (&["z"], Channel::Z),
        (&["w"], Channel::W),
        (&["qw", "q0"], Channel::Qw),
        (&["qx", "q1"], Channel::Qx),
        (&["qy", "q2"], Channel::Qy),
        (&["qz", "q3"], Channel::Qz),
        (
            &["a", "az", "azim", "azimuth", "yaw", "heading"],
            Channel::Az,
        ),
        (&["e", "el", "elev", "elevation", "pitch"], Channel::El),
        (&["r", "ro", "roll"], Channel::Ro),
        (&["valid"], Channel::Valid),
    ];
    WORDS
        .iter()
        .find(|(words, _)| is(w, words))
        .map(|(_, c)| *c)
}

/// A column that names no sensor: time, frame, sensor id, validity, ignored extras.
fn special(name: &str, hint: Option<&str>) -> Option<Column<'static>> {
    let millis = hint.is_some_and(|h| h.eq_ignore_ascii_case("ms"));
    if is(name, &["time_ms", "timems", "ms", "milliseconds"]) {
        return Some(Column::Time(TimeUnit::Millis));
    }
    if is(
        name,
        &[
            "time",
            "t",
            "timestamp",
            "time_s",
            "times",
            "seconds",
            "sec",
            "secs",
        ],
    ) {
        return Some(Column::Time(if millis {
            TimeUnit::Millis
        } else {
            TimeUnit::Seconds
        }));
    }
    if is(
        name,
        &[
            "frame",
            "frame#",
            "frameno",
            "frame_no",
            "frame_number",
            "framenumber",
            "sample",
            "sample#",
            "index",
            "idx",
        ],
    ) {
        return Some(Column::Frame);
    }
    if is(
        name,
        &[
            "sensor",
            "station",
            "bird",
            "marker",
            "sensor_id",
            "sensorid",
            "station_id",
            "stationid",
            "bird_id",
            "receiver",
            "sensor_index",
            "id",
        ],
    ) {
        return Some(Column::Sensor);
    }
    if is(name, &["valid", "ok"]) {
        return Some(Column::Valid);
    }
    if is(
        name,
        &[
            "quality",
            "status",
            "error",
            "button",
            "buttons",
            "udp",
            "subject",
            "subject_id",
            "trial",
            "distortion",
            // kokkaku's own labelled CSV: the body part a sensor was labelled with.
            "part",
        ],
    ) {
        return Some(Column::Ignored);
    }
    None
}

/// The role a sensor key's prefix or suffix word gives, and the key without it.
fn role_of(key: &str) -> (&str, Role) {
    const ROLES: &[(&str, Role)] = &[
        ("location", Role::Position),
        ("position", Role::Position),
        ("loc", Role::Position),
        ("pos", Role::Position),
        ("quaternion", Role::Quaternion),
        ("orientation", Role::Quaternion),
        ("quat", Role::Quaternion),
        ("ori", Role::Quaternion),
        ("q", Role::Quaternion),
        ("euler", Role::Euler),
        ("angles", Role::Euler),
        ("angle", Role::Euler),
        ("ang", Role::Euler),
    ];
    for (word, role) in ROLES {
        if key.eq_ignore_ascii_case(word) {
            return ("", *role);
        }
        let n = word.len();
        // `loc1`, `loc_1`: the word, then a digit or a separator.
        if key.len() > n && key.is_char_boundary(n) && key[..n].eq_ignore_ascii_case(word) {
            let rest = &key[n..];
            if rest.starts_with(|c: char| c.is_ascii_digit() || SEPARATORS.contains(&c)) {
                let rest = rest.trim_start_matches(SEPARATORS);
                if !rest.is_empty() {
                    return (rest, *role);
                }
            }
        }
        // `S1_pos`: a separator, then the word.
        if key.len() > n + 1 && key.is_char_boundary(key.len() - n) {
            let (head, tail) = key.split_at(key.len() - n);
            if tail.eq_ignore_ascii_case(word) && head.ends_with(SEPARATORS) {
                let head = head.trim_end_matches(SEPARATORS);
                if !head.is_empty() {
                    return (head, *role);
                }
            }
        }
    }
    (key, Role::Plain)
}

/// What a header cell names.
///
/// ```text
/// S1_x  S1.qw  x1  az1  loc1_x  quat2_w  time  frame  sensor  x (mm)
/// ```
pub(crate) fn classify(raw: &str) -> Column<'_> {
    let (name, hint) = clean(raw);
    if name.is_empty() {
        return Column::Unknown;
    }
    if let Some(c) = special(name, hint) {
        return c;
    }
    if let Some(channel) = channel_word(name) {
        return Column::Value {
            sensor: "",
            role: Role::Plain,
            channel,
        };
    }
    if let Some(i) = name.rfind(SEPARATORS) {
        let pre = name[..i].trim_end_matches(SEPARATORS);
        let post = &name[i + 1..];
        if pre.is_empty() || post.is_empty() {
            return Column::Unknown;
        }
        if let Some(channel) = channel_word(post) {
            let (sensor, role) = role_of(pre);
            return Column::Value {
                sensor,
                role,
                channel,
            };
        }
        // `x_1`: the channel first, then the sensor.
        if let Some(channel) = channel_word(pre) {
            return Column::Value {
                sensor: post,
                role: Role::Plain,
                channel,
            };
        }
        return Column::Unknown;
    }
    // `x1`, `az12`, `qw3`: a channel word and the sensor's number.
    let digits = name.bytes().rev().take_while(u8::is_ascii_digit).count();
    if digits > 0 && digits < name.len() {
        let (word, number) = name.split_at(name.len() - digits);
        if let Some(channel) = channel_word(word) {
            return Column::Value {
                sensor: number,
                role: Role::Plain,
                channel,
            };
        }
    }
    // `Sensor1X`, `S2qw`, `1Y`: a key ending in its number, then the channel word, with no
    // separator (the number is what tells where the key ends).
    if let Some(last_digit) = name.rfind(|c: char| c.is_ascii_digit())
        && last_digit + 1 < name.len()
        && let Some(channel) = channel_word(&name[last_digit + 1..])
    {
        let (sensor, role) = role_of(&name[..=last_digit]);
        return Column::Value {
            sensor,
            role,
            channel,
        };
    }
    Column::Unknown
}

#[cfg(test)]
mod tests {
    use super::*;

    fn value(sensor: &str, role: Role, channel: Channel) -> Column<'_> {
        Column::Value {
            sensor,
            role,
            channel,
        }
    }

    #[test]
    fn wide_names() {
        assert_eq!(classify("S1_x"), value("S1", Role::Plain, Channel::X));
        assert_eq!(classify("S1.qw"), value("S1", Role::Plain, Channel::Qw));
        assert_eq!(classify("x1"), value("1", Role::Plain, Channel::X));
        assert_eq!(classify("az12"), value("12", Role::Plain, Channel::Az));
        assert_eq!(classify("w1"), value("1", Role::Plain, Channel::W));
        assert_eq!(classify("loc1_x"), value("1", Role::Position, Channel::X));
        assert_eq!(
            classify("quat2_w"),
            value("2", Role::Quaternion, Channel::W)
        );
        assert_eq!(
            classify("S1_pos_y"),
            value("S1", Role::Position, Channel::Y)
        );
        assert_eq!(classify("x_3"), value("3", Role::Plain, Channel::X));
        assert_eq!(
            classify("Sensor1X"),
            value("Sensor1", Role::Plain, Channel::X)
        );
        assert_eq!(classify("S2qw"), value("S2", Role::Plain, Channel::Qw));
        assert_eq!(classify("1Y"), value("1", Role::Plain, Channel::Y));
        assert_eq!(classify("loc1x"), value("1", Role::Position, Channel::X));
        assert_eq!(classify("S1Q"), Column::Unknown);
        assert_eq!(
            classify("Head_Yaw"),
            value("Head", Role::Plain, Channel::Az)
        );
        assert_eq!(
            classify("posterior_x"),
            value("posterior", Role::Plain, Channel::X)
        );
    }

    #[test]
    fn long_and_special_names() {
        assert_eq!(classify(" \"x\" "), value("", Role::Plain, Channel::X));
        assert_eq!(classify("q0"), value("", Role::Plain, Channel::Qw));
        assert_eq!(classify("Time"), Column::Time(TimeUnit::Seconds));
        assert_eq!(classify("time (ms)"), Column::Time(TimeUnit::Millis));
        assert_eq!(classify("Frame#"), Column::Frame);
        assert_eq!(classify("Station"), Column::Sensor);
        assert_eq!(classify("quality"), Column::Ignored);
        assert_eq!(classify("banana"), Column::Unknown);
        assert_eq!(classify("1.5"), Column::Unknown);
    }

    #[test]
    fn unit_hints() {
        assert_eq!(clean("x (mm)"), ("x", Some("mm")));
        assert_eq!(clean("S1_y [cm]"), ("S1_y", Some("cm")));
        assert_eq!(clean("x_m"), ("x", Some("m")));
        assert_eq!(clean("z_mm"), ("z", Some("mm")));
        assert_eq!(classify("y_m"), value("", Role::Plain, Channel::Y));
        assert_eq!(classify("x_3"), value("3", Role::Plain, Channel::X));
        assert_eq!(classify("part"), Column::Ignored);
        assert_eq!(clean("x"), ("x", None));
    }
}
