//! A scenario's pointing constraints as its file gives them, validated into [`Cone`]s: the
//! one-sensor shorthand (`sensor_axis` + `keep_out`), several sensors each with their own
//! keep-out cones (`sensors`), and keep-in cones on any body axis (`keep_in`);
//! docs/scenario-format.md.

use serde::Deserialize;
use serde_json::Value;

use crate::domain::attitude::{norm, unit, Quaternion, Vector3};
use crate::domain::cone::{Cone, ConeKind};
use crate::domain::error::{End, Result, SlewError};

/// The name of the shorthand's one sensor, in reports.
pub const SHORTHAND_SENSOR: &str = "sensor";

/// A keep-out cone as a file gives it.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct ConeFile {
    name: String,
    direction: [f64; 3],
    half_angle_deg: f64,
}

/// One sensor of `sensors`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct SensorFile {
    name: String,
    axis: [f64; 3],
    #[serde(default)]
    keep_out: Vec<ConeFile>,
}

/// One entry of `keep_in`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct KeepInFile {
    name: String,
    axis: [f64; 3],
    direction: [f64; 3],
    half_angle_deg: f64,
}

/// The pointing fields of a scenario file.
pub(crate) struct PointingFile<'a> {
    pub sensor_axis: Option<[f64; 3]>,
    pub keep_out: &'a [ConeFile],
    pub sensors: Option<&'a [SensorFile]>,
    pub keep_in: &'a [KeepInFile],
    /// The raw file, to tell a field written empty from one left out.
    pub raw: &'a Value,
}

/// A body axis whose pointing is constrained or drawn: a sensor, or a keep-in entry's axis.
#[derive(Debug, Clone, PartialEq)]
pub struct Sensor {
    /// Its name.
    pub name: String,
    /// Unit axis in the body frame.
    pub axis: Vector3,
}

/// The validated constraints: the sensors (the first is the one a plan's `sensor` series
/// follows), the keep-in axes after them, and every cone with the field it came from.
pub struct Pointing {
    /// Sensors, then keep-in axes.
    pub sensors: Vec<Sensor>,
    /// Every cone: the sensors' keep-out cones in order, then the keep-in cones.
    pub cones: Vec<Cone>,
    /// Per cone, its field path in the file (`keep_out[0]`, `sensors[1].keep_out[0]`, ...).
    pub fields: Vec<String>,
}

/// Validates the pointing fields: every direction finite and non-zero, keep-out half-angles
/// strictly inside (0, 90) deg, keep-in ones inside (0, 180) deg, names non-empty, sensor names
/// distinct, and the shorthand and `sensors` not both given.
pub(crate) fn pointing(file: &str, f: PointingFile) -> Result<Pointing> {
    let err = |field: &str, message: String| SlewError::input(file, field, message);
    let mut out = Pointing {
        sensors: Vec::new(),
        cones: Vec::new(),
        fields: Vec::new(),
    };
    match f.sensors {
        Some(sensors) => {
            for shorthand in ["sensor_axis", "keep_out"] {
                if f.raw.get(shorthand).is_some() {
                    return Err(err(
                        "sensors",
                        format!(
                            "expected either `sensors` or the one-sensor shorthand \
                             `sensor_axis` + `keep_out`, not both (`{shorthand}` is given too)"
                        ),
                    ));
                }
            }
            if sensors.is_empty() {
                return Err(err("sensors", "expected at least one sensor".into()));
            }
            for (i, sensor) in sensors.iter().enumerate() {
                let field = format!("sensors[{i}]");
                let name = named(file, &field, &sensor.name)?;
                if out.sensors.iter().any(|s| s.name == name) {
                    return Err(err(
                        &format!("{field}.name"),
                        format!("expected distinct sensor names, '{name}' is used twice"),
                    ));
                }
                let axis = direction(file, &format!("{field}.axis"), sensor.axis)?;
                out.sensors.push(Sensor {
                    name: name.clone(),
                    axis,
                });
                let label = |cone: &str| format!("{name}: {cone}");
                keep_out(file, &mut out, &sensor.keep_out, &name, axis, &field, label)?;
            }
        }
        None => {
            let axis = match f.sensor_axis {
                Some(a) => direction(file, "sensor_axis", a)?,
                None => [1.0, 0.0, 0.0],
            };
            out.sensors.push(Sensor {
                name: SHORTHAND_SENSOR.into(),
                axis,
            });
            let label = |cone: &str| cone.to_string();
            keep_out(
                file,
                &mut out,
                f.keep_out,
                SHORTHAND_SENSOR,
                axis,
                "",
                label,
            )?;
        }
    }
    for (i, entry) in f.keep_in.iter().enumerate() {
        let field = format!("keep_in[{i}]");
        let name = named(file, &field, &entry.name)?;
        let axis = direction(file, &format!("{field}.axis"), entry.axis)?;
        let d = direction(file, &format!("{field}.direction"), entry.direction)?;
        let a = half_angle(file, &field, entry.half_angle_deg, 180.0)?;
        out.sensors.push(Sensor {
            name: name.clone(),
            axis,
        });
        out.cones
            .push(Cone::keep_in(&name, axis, d, a.to_radians()));
        out.fields.push(field);
    }
    Ok(out)
}

/// Appends the keep-out cones of one sensor; `prefix` is its field path (`""` for the
/// shorthand), `label` names a cone in reports.
fn keep_out(
    file: &str,
    out: &mut Pointing,
    cones: &[ConeFile],
    sensor: &str,
    axis: Vector3,
    prefix: &str,
    label: impl Fn(&str) -> String,
) -> Result<()> {
    for (i, cone) in cones.iter().enumerate() {
        let field = if prefix.is_empty() {
            format!("keep_out[{i}]")
        } else {
            format!("{prefix}.keep_out[{i}]")
        };
        let name = named(file, &field, &cone.name)?;
        let d = direction(file, &format!("{field}.direction"), cone.direction)?;
        let a = half_angle(file, &field, cone.half_angle_deg, 90.0)?;
        out.cones.push(Cone::keep_out(
            &label(&name),
            sensor,
            axis,
            d,
            a.to_radians(),
        ));
        out.fields.push(field);
    }
    Ok(())
}

/// Refuses a start or target attitude that already violates a cone: no path can then keep
/// the constraint, so the scenario is infeasible as written.
pub(crate) fn ends_clear(file: &str, p: &Pointing, ends: [(End, &Quaternion); 2]) -> Result<()> {
    for (end, q) in ends {
        let which = end.field();
        for (cone, field) in p.cones.iter().zip(&p.fields) {
            let s = cone.pointing(q);
            if cone.intrusion_deg(&s) <= 0.0 {
                continue;
            }
            let (d, a) = cone.as_given();
            let angle = crate::domain::attitude::dot(&s, &d).clamp(-1.0, 1.0).acos();
            let (place, body) = match cone.kind {
                ConeKind::KeepOut => ("inside", "sensor direction"),
                ConeKind::KeepIn => ("outside", "axis"),
            };
            let sensor = if cone.sensor == SHORTHAND_SENSOR {
                String::new()
            } else {
                format!(" '{}'", cone.sensor)
            };
            let kind = match cone.kind {
                ConeKind::KeepOut => "",
                ConeKind::KeepIn => "keep-in ",
            };
            return Err(SlewError::input_at_end(
                file,
                field,
                end,
                format!(
                    "infeasible scenario: the {which}{sensor} {body} lies {place} the {kind}'{}' \
                     cone ({:.3} deg from its axis, half-angle {a:.3} deg)",
                    cone.name,
                    angle.to_degrees(),
                ),
            ));
        }
    }
    Ok(())
}

/// The fields that are objects must be written as objects (see `scenario::require_objects`).
pub(crate) fn object_paths(raw: &Value) -> Vec<(String, &Value)> {
    let mut out = Vec::new();
    fn items(v: Option<&Value>) -> Vec<&Value> {
        v.and_then(Value::as_array)
            .map(|a| a.iter().collect())
            .unwrap_or_default()
    }
    for key in ["keep_out", "keep_in", "sensors"] {
        for (i, c) in items(raw.get(key)).into_iter().enumerate() {
            out.push((format!("{key}[{i}]"), c));
        }
    }
    for (i, s) in items(raw.get("sensors")).into_iter().enumerate() {
        for (j, c) in items(s.get("keep_out")).into_iter().enumerate() {
            out.push((format!("sensors[{i}].keep_out[{j}]"), c));
        }
    }
    out
}

/// A half-angle strictly between 0 and `max` degrees, in degrees.
fn half_angle(file: &str, field: &str, a: f64, max: f64) -> Result<f64> {
    if a.is_finite() && a > 0.0 && a < max {
        return Ok(a);
    }
    Err(SlewError::input(
        file,
        format!("{field}.half_angle_deg"),
        format!("expected an angle strictly between 0 and {max} degrees, got {a}"),
    ))
}

fn named(file: &str, field: &str, name: &str) -> Result<String> {
    if name.trim().is_empty() {
        return Err(SlewError::input(
            file,
            format!("{field}.name"),
            "expected a non-empty name",
        ));
    }
    Ok(name.to_string())
}

/// A unit vector from a finite, non-zero one.
pub(crate) fn direction(file: &str, field: &str, v: [f64; 3]) -> Result<Vector3> {
    if v.iter().any(|x| !x.is_finite()) {
        return Err(SlewError::input(
            file,
            field,
            format!("expected finite numbers, got {v:?}"),
        ));
    }
    let n = norm(&v);
    if n < 1e-12 {
        return Err(SlewError::input(
            file,
            field,
            format!("expected a non-zero direction, got {v:?}"),
        ));
    }
    Ok(unit(&v))
}

#[cfg(test)]
mod tests {
    use crate::domain::cone::ConeKind;
    use crate::domain::scenario::Scenario;

    /// 90 deg about z from rest; a telescope on x, a star tracker on y, an antenna on z.
    const TWO_SENSORS: &str = r#"{"name": "two", "inertia": [1, 1, 1], "torque_limit": 1,
        "initial": {"quaternion": [0, 0, 0, 1]}, "target": {"axis": [0, 0, 1], "angle_deg": 90},
        "sensors": [
          {"name": "telescope", "axis": [1, 0, 0],
           "keep_out": [{"name": "sun", "direction": [0.7071, 0.7071, 0], "half_angle_deg": 30}]},
          {"name": "tracker", "axis": [0, 1, 0],
           "keep_out": [{"name": "sun", "direction": [0.7071, 0.7071, 0], "half_angle_deg": 20}]}],
        "keep_in": [{"name": "antenna", "axis": [0, 0, 1], "direction": [0, 0.5, 1],
                     "half_angle_deg": 70}],
        "final_time": {"min": 1, "max": 9}}"#;

    #[test]
    fn sensors_and_keep_in_give_one_cone_each_on_its_own_axis() {
        let s = Scenario::parse("t.json", TWO_SENSORS).unwrap();
        let names: Vec<&str> = s.cones.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(names, ["telescope: sun", "tracker: sun", "antenna"]);
        assert_eq!(s.cones[1].axis, [0.0, 1.0, 0.0]);
        assert_eq!(s.cones[2].kind, ConeKind::KeepIn);
        assert!((s.cones[2].half_angle.to_degrees() - 110.0).abs() < 1e-9);
        assert_eq!(s.sensor_axis(), [1.0, 0.0, 0.0], "the first sensor's");
        let sensors: Vec<&str> = s.sensors.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(sensors, ["telescope", "tracker", "antenna"]);
    }

    #[test]
    fn errors_name_the_pointing_field() {
        let cases = [
            (
                TWO_SENSORS.replace("\"sensors\"", "\"sensor_axis\": [1, 0, 0], \"sensors\""),
                "sensors",
                "not both",
            ),
            (
                TWO_SENSORS.replace("\"tracker\"", "\"telescope\""),
                "sensors[1].name",
                "twice",
            ),
            (
                TWO_SENSORS.replace("\"axis\": [0, 1, 0]", "\"axis\": [0, 0, 0]"),
                "sensors[1].axis",
                "non-zero",
            ),
            (
                TWO_SENSORS.replace("\"half_angle_deg\": 20", "\"half_angle_deg\": 90"),
                "sensors[1].keep_out[0].half_angle_deg",
                "between 0 and 90",
            ),
            (
                TWO_SENSORS.replace("\"half_angle_deg\": 70", "\"half_angle_deg\": 180"),
                "keep_in[0].half_angle_deg",
                "between 0 and 180",
            ),
            (
                TWO_SENSORS.replace("\"name\": \"antenna\",", "\"name\": \"antenna\", \"roll\": 1,"),
                "keep_in[0]",
                "roll",
            ),
            (
                TWO_SENSORS.replace(
                    "{\"name\": \"antenna\", \"axis\": [0, 0, 1], \"direction\": [0, 0.5, 1],\n                     \"half_angle_deg\": 70}",
                    "[0, 0, 1]",
                ),
                "keep_in[0]",
                "object",
            ),
        ];
        for (text, field, words) in cases {
            let e = Scenario::parse("t.json", &text).unwrap_err().to_string();
            assert!(
                e.starts_with("t.json") && e.contains(field),
                "{e} should name {field}"
            );
            assert!(e.contains(words), "{e} should say {words}");
        }
        let empty = TWO_SENSORS.replace(
            &TWO_SENSORS[TWO_SENSORS.find("\"sensors\"").unwrap()
                ..TWO_SENSORS.find("\"keep_in\"").unwrap()],
            "\"sensors\": [],\n        ",
        );
        let e = Scenario::parse("t.json", &empty).unwrap_err().to_string();
        assert!(e.contains("sensors") && e.contains("at least one"), "{e}");
    }

    #[test]
    fn ends_outside_a_keep_in_cone_or_inside_a_keep_out_one_are_infeasible() {
        // The antenna (body z) stays on inertial z through a rotation about z: 26.6 deg from
        // (0, 0.5, 1); a 20 deg keep-in cone leaves both ends outside.
        let narrow = TWO_SENSORS.replace("\"half_angle_deg\": 70", "\"half_angle_deg\": 20");
        let e = Scenario::parse("t.json", &narrow).unwrap_err().to_string();
        assert!(
            e.contains("keep_in[0]") && e.contains("outside the keep-in 'antenna' cone"),
            "{e}"
        );
        assert!(e.contains("26.565 deg"), "{e}");
        // The tracker (body y) ends on inertial -x: a Sun at -x covers its target direction.
        let covered = TWO_SENSORS.replace(
            "\"direction\": [0.7071, 0.7071, 0], \"half_angle_deg\": 20",
            "\"direction\": [-1, 0, 0], \"half_angle_deg\": 20",
        );
        let e = Scenario::parse("t.json", &covered).unwrap_err().to_string();
        assert!(
            e.contains("sensors[1].keep_out[0]") && e.contains("target 'tracker'"),
            "{e}"
        );
    }
}
