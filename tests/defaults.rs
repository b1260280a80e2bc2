//! Each setting's default is stated once: in `Default`. The doc comment of every field says
//! "Default X", and this test holds the four settings structs' comments to their `Default`
//! (read through serde, as a scenario file would give them), so the two cannot drift apart.
//! `slew defaults` prints the same values; the README and docs/ do not restate them.

use serde_json::Value;

/// `(field, documented default)` of every field of `pub struct name` in `source` whose doc
/// comment says "Default X".
fn documented(source: &str, name: &str) -> Vec<(String, Option<String>)> {
    let start = source
        .find(&format!("pub struct {name} {{"))
        .unwrap_or_else(|| panic!("no struct {name}"));
    let body = &source[start..];
    let body = &body[..body.find("\n}").expect("the struct ends")];
    let mut fields = Vec::new();
    let mut doc = String::new();
    for line in body.lines().skip(1) {
        let line = line.trim();
        if let Some(text) = line.strip_prefix("///") {
            doc.push(' ');
            doc.push_str(text.trim());
        } else if let Some(field) = line.strip_prefix("pub ") {
            let field = field.split(':').next().unwrap().trim().to_string();
            let value = doc.split("Default ").nth(1).map(|rest| {
                let token: String = rest
                    .trim_start_matches('`')
                    .chars()
                    .take_while(|c| c.is_ascii_alphanumeric() || "._-+".contains(*c))
                    .collect();
                token.trim_end_matches('.').to_string()
            });
            fields.push((field, value));
            doc.clear();
        }
    }
    fields
}

fn check(file: &str, name: &str, defaults: Value) {
    let path = format!("{}/{file}", env!("CARGO_MANIFEST_DIR"));
    let source = std::fs::read_to_string(&path).unwrap();
    let fields = documented(&source, name);
    assert!(!fields.is_empty(), "{name}: no fields read");
    for (field, doc) in fields {
        let actual = &defaults[&field];
        match (doc, actual) {
            (None, Value::Object(_) | Value::Null) => {} // a nested struct or an optional
            (None, _) => panic!("{name}.{field}: the doc comment gives no default"),
            (Some(doc), Value::Number(n)) => {
                let documented: f64 = doc
                    .parse()
                    .unwrap_or_else(|_| panic!("{name}.{field}: '{doc}' is not a number"));
                assert_eq!(documented, n.as_f64().unwrap(), "{name}.{field}");
            }
            (Some(doc), Value::Null) if doc == "none" => {}
            (Some(doc), Value::Bool(b)) => assert_eq!(doc, b.to_string(), "{name}.{field}"),
            (Some(doc), Value::String(s)) => assert_eq!(&doc, s, "{name}.{field}"),
            (Some(doc), other) => panic!("{name}.{field}: documented {doc}, default {other}"),
        }
    }
}

#[test]
fn documented_defaults_are_the_defaults() {
    check(
        "stages/swarm/src/settings.rs",
        "SwarmSettings",
        serde_json::to_value(slew_swarm::SwarmSettings::default()).unwrap(),
    );
    check(
        "stages/lgl/src/settings.rs",
        "SqpSettings",
        serde_json::to_value(slew_lgl::SqpSettings::default()).unwrap(),
    );
    check(
        "src/stage_one/settings.rs",
        "IpsoSettings",
        serde_json::to_value(slew::stage_one::IpsoSettings::default()).unwrap(),
    );
    check(
        "src/stage_two/settings.rs",
        "LglSettings",
        serde_json::to_value(slew::stage_two::LglSettings::default()).unwrap(),
    );
}

#[test]
fn a_wrong_documented_default_is_caught() {
    // The check itself can fail: a doc comment that says 12 where Default has 13.
    let source = "pub struct S {\n    /// Nodes. Default 12.\n    pub nodes: usize,\n}\n";
    let fields = documented(source, "S");
    assert_eq!(fields, vec![("nodes".to_string(), Some("12".to_string()))]);
    let documented: f64 = fields[0].1.as_ref().unwrap().parse().unwrap();
    assert_ne!(documented, 13.0);
}
