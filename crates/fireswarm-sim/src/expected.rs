//! Clearer messages for values of the wrong type. A serde enum given a table or a list (say
//! `federation.scope = ["paper"]`) fails with its deserializer's words ("invalid type: unit
//! variant, expected string only"), which do not say what is accepted: the config types'
//! JSON Schema does, so the message is rewritten from it.

use serde_json::Value;

/// `message` for the value at `path` (serde_path_to_error's form: `env.extra_obs[0]`), with
/// the accepted values named where the schema lists them and the message does not.
pub fn explain(schema: &Value, path: &str, message: &str) -> String {
    if !message.contains("unit variant") && !message.contains("expected string only") {
        return message.to_string();
    }
    match accepted(schema, path) {
        Some(values) => format!("expected one of {} (a string)", values.join(", ")),
        None => message.to_string(),
    }
}

/// The strings the schema accepts at `path`, if it is a string enum.
fn accepted(root: &Value, path: &str) -> Option<Vec<String>> {
    let mut here = resolve(root, root);
    for part in path.split('.') {
        let (name, indexed) = match part.split_once('[') {
            Some((name, _)) => (name, true),
            None => (part, false),
        };
        here = resolve(root, here.get("properties")?.get(name)?);
        if indexed {
            here = resolve(root, here.get("items")?);
        }
    }
    let values: Vec<String> = here
        .get("oneOf")
        .or_else(|| here.get("enum"))?
        .as_array()?
        .iter()
        .map(|v| v.get("const").unwrap_or(v).as_str().map(|s| format!("\"{s}\"")))
        .collect::<Option<_>>()?;
    (!values.is_empty()).then_some(values)
}

/// `schema` with a `$ref` into `root`'s `$defs` followed, and an `Option`'s null branch
/// dropped (`anyOf: [T, null]` is `T`).
pub fn resolve<'a>(root: &'a Value, schema: &'a Value) -> &'a Value {
    if let Some(name) = schema.get("$ref").and_then(Value::as_str).and_then(|r| r.rsplit('/').next()) {
        return resolve(root, &root["$defs"][name]);
    }
    if let Some([a, b]) = schema.get("anyOf").and_then(Value::as_array).map(Vec::as_slice) {
        let null = |v: &Value| v.get("type") == Some(&Value::from("null"));
        if null(b) {
            return resolve(root, a);
        }
        if null(a) {
            return resolve(root, b);
        }
    }
    schema
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_string_enum_given_a_list_names_what_it_accepts() {
        let schema = serde_json::to_value(schemars::schema_for!(crate::scenario::ScenarioConfig)).unwrap();
        let m = explain(&schema, "env.action_frame", "invalid type: unit variant, expected string only");
        assert_eq!(m, "expected one of \"world\", \"front\" (a string)");
        let m = explain(&schema, "env.extra_obs[1]", "invalid type: unit variant, expected string only");
        assert!(m.contains("\"front_heading\"") && m.contains("\"gaps\""), "{m}");
        // Other messages, and paths that are not string enums, are kept.
        assert_eq!(explain(&schema, "env.dt_s", "invalid type: string"), "invalid type: string");
        assert_eq!(explain(&schema, "env.dt_s", "expected string only"), "expected string only");
    }
}
