//! Generated modelDescriptions: structure, and the table-vs-XML comparison in both
//! directions.

mod lag_model;

use fmu_export::xml::{FmiVersion, compare_with_table, model_description};
use lag_model::Lag;

#[test]
fn generated_descriptions_agree_with_the_table() {
    for v in [FmiVersion::Fmi2, FmiVersion::Fmi3] {
        let xml = model_description::<Lag>(v).unwrap();
        assert_eq!(compare_with_table::<Lag>(&xml, v), Vec::<String>::new());
    }
}

#[test]
fn fmi2_description_has_units_types_and_structure() {
    let xml = model_description::<Lag>(FmiVersion::Fmi2).unwrap();
    let doc = roxmltree::Document::parse(&xml).unwrap();
    let root = doc.root_element();
    assert_eq!(root.attribute("fmiVersion"), Some("2.0"));
    let units: Vec<_> = doc
        .descendants()
        .filter(|n| n.has_tag_name("Unit"))
        .filter_map(|n| n.attribute("name"))
        .collect();
    assert_eq!(units, ["s", "A"]);
    let item = doc.descendants().find(|n| n.has_tag_name("Item")).unwrap();
    assert_eq!(item.attribute("name"), Some("linear"));
    // gain_out (index 5: time is 1) depends on u (index 2); y depends on nothing.
    let outputs: Vec<_> = doc
        .descendants()
        .find(|n| n.has_tag_name("Outputs"))
        .unwrap()
        .children()
        .filter(|n| n.is_element())
        .map(|n| {
            (
                n.attribute("index").unwrap().to_owned(),
                n.attribute("dependencies").unwrap().to_owned(),
            )
        })
        .collect();
    assert_eq!(
        outputs,
        [
            ("4".to_owned(), "".to_owned()),
            ("5".to_owned(), "2".to_owned()),
            ("10".to_owned(), "".to_owned())
        ]
    );
    // Outputs with initial=calculated carry no start; inputs and parameters do.
    let real_of = |name: &str| {
        doc.descendants()
            .find(|n| n.attribute("name") == Some(name))
            .unwrap()
            .children()
            .find(|c| c.has_tag_name("Real"))
            .unwrap()
    };
    assert_eq!(real_of("y").attribute("start"), None);
    assert_eq!(real_of("u").attribute("start"), Some("0.0"));
    assert!(xml.contains("<Real unit=\"s\" start=\"0.1\"/>"));
}

#[test]
fn fmi3_description_has_time_and_string_start() {
    let xml = model_description::<Lag>(FmiVersion::Fmi3).unwrap();
    let doc = roxmltree::Document::parse(&xml).unwrap();
    let time = doc
        .descendants()
        .find(|n| n.attribute("name") == Some("time"))
        .unwrap();
    assert_eq!(time.attribute("causality"), Some("independent"));
    let label = doc
        .descendants()
        .find(|n| n.attribute("name") == Some("label"))
        .unwrap();
    assert_eq!(
        label
            .children()
            .find(|c| c.has_tag_name("Start"))
            .unwrap()
            .attribute("value"),
        Some("lag")
    );
    let shape = doc
        .descendants()
        .find(|n| n.attribute("name") == Some("shape"))
        .unwrap();
    assert_eq!(shape.tag_name().name(), "Enumeration");
    assert_eq!(shape.attribute("declaredType"), Some("Shape"));
    let out = doc
        .descendants()
        .find(|n| n.has_tag_name("Output") && n.attribute("valueReference") == Some("4"))
        .unwrap();
    assert_eq!(out.attribute("dependencies"), Some("1"));
}

#[test]
fn comparison_names_what_differs_in_either_direction() {
    let xml = model_description::<Lag>(FmiVersion::Fmi3).unwrap();
    // A variable only in the code (removed from the XML) …
    let start = xml.find("    <Float64 name=\"k\"").unwrap();
    let end = start + xml[start..].find('\n').unwrap() + 1;
    let mut missing = xml.clone();
    missing.replace_range(start..end, "");
    let p = compare_with_table::<Lag>(&missing, FmiVersion::Fmi3);
    assert_eq!(p, ["`k` (vr 5) is in the code but not in the XML"]);
    // … one only in the XML …
    let extra = xml.replace(
        "  </ModelVariables>",
        "    <Float64 name=\"ghost\" valueReference=\"99\" causality=\"output\"/>\n  </ModelVariables>",
    );
    let p = compare_with_table::<Lag>(&extra, FmiVersion::Fmi3);
    assert_eq!(
        p,
        ["`ghost` (vr Some(99)) is in the XML but not in the code"]
    );
    // … and a changed attribute.
    let unit = xml.replace("name=\"tau\" valueReference=\"2\" description=\"time constant\" causality=\"parameter\" variability=\"fixed\" unit=\"s\"", "name=\"tau\" valueReference=\"2\" description=\"time constant\" causality=\"parameter\" variability=\"fixed\" unit=\"ms\"");
    assert_ne!(unit, xml);
    let p = compare_with_table::<Lag>(&unit, FmiVersion::Fmi3);
    assert_eq!(
        p,
        ["`tau`: unit is Some(\"s\") in the code but Some(\"ms\") in the XML"]
    );
}

/// A model whose variable table is chosen per test thread, to show what the XML writer
/// makes of declared ranges and which tables it refuses.
mod probe {
    use fmu_export::{Context, EnumType, FmuModel, ModelError, ParamError, StepResult, Variable};
    use serde::{Deserialize, Serialize};
    use std::cell::Cell;

    #[derive(Clone, Serialize, Deserialize)]
    pub struct Probe {
        pub n: i32,
        pub mode: i32,
        pub x: f64,
        pub on: bool,
    }

    pub static MODE: EnumType = EnumType {
        name: "Mode",
        description: "",
        items: &[("a", 1, ""), ("b", 2, ""), ("c", 3, "")],
    };

    fn n() -> Variable<Probe> {
        Variable::int32("n", 1, |m: &Probe| m.n)
            .set_i32(|m, v| m.n = v)
            .parameter()
    }
    fn x() -> Variable<Probe> {
        Variable::float64("x", 3, |m: &Probe| m.x)
            .set_f64(|m, v| m.x = v)
            .parameter()
    }

    /// Table 0 is valid; the others each break one rule.
    pub static TABLES: std::sync::LazyLock<Vec<Vec<Variable<Probe>>>> =
        std::sync::LazyLock::new(|| {
            vec![
                vec![
                    n().int_range(1, 1000),
                    Variable::enumeration("mode", 2, &MODE, |m: &Probe| m.mode)
                        .set_i32(|m, v| m.mode = v)
                        .parameter()
                        .int_range(1, 3),
                    x().unit("N.m.s").range(0.5, 2.0),
                    Variable::int32("count", 4, |m: &Probe| m.n)
                        .output()
                        .discrete()
                        .int_range(i32::MIN, i32::MAX),
                ],
                vec![n().min(0.5)],
                vec![n().int_range(5, 1000)],
                vec![x().range(2.0, 1.0)],
                vec![
                    Variable::boolean("on", 5, |m: &Probe| m.on)
                        .set_bool(|m, v| m.on = v)
                        .parameter()
                        .min(0.0),
                ],
                vec![n().max(3e9)],
            ]
        });

    thread_local! {
        pub static TABLE: Cell<usize> = const { Cell::new(0) };
    }

    impl FmuModel for Probe {
        const MODEL_IDENTIFIER: &'static str = "Probe";
        const INSTANTIATION_TOKEN: &'static str = "{probe-1}";
        const DESCRIPTION: &'static str = "range probe";
        const DOCUMENTATION_HTML: &'static str = "";
        fn new() -> Self {
            Probe {
                n: 3,
                mode: 2,
                x: 1.0,
                on: false,
            }
        }
        fn variables() -> &'static [Variable<Self>] {
            &TABLES[TABLE.get()]
        }
        fn validate(&self) -> Result<(), ParamError> {
            Ok(())
        }
        fn do_step(&mut self, _: &mut Context, _: f64, _: f64) -> Result<StepResult, ModelError> {
            Ok(StepResult::Complete)
        }
    }
}

#[test]
fn integer_ranges_are_written_as_integers() {
    probe::TABLE.set(0);
    let fmi2 = model_description::<probe::Probe>(FmiVersion::Fmi2).unwrap();
    // The schemas type Integer/Int32/Enumeration min and max as xs:int: "1.0" is invalid.
    assert!(
        fmi2.contains("<Integer min=\"1\" max=\"1000\" start=\"3\"/>"),
        "{fmi2}"
    );
    assert!(fmi2.contains("<Enumeration declaredType=\"Mode\" min=\"1\" max=\"3\" start=\"2\"/>"));
    assert!(fmi2.contains("<Real unit=\"N.m.s\" min=\"0.5\" max=\"2.0\" start=\"1.0\"/>"));
    assert!(fmi2.contains("<Integer min=\"-2147483648\" max=\"2147483647\"/>"));
    let fmi3 = model_description::<probe::Probe>(FmiVersion::Fmi3).unwrap();
    assert!(fmi3.contains("variability=\"fixed\" min=\"1\" max=\"1000\" start=\"3\"/>"));
    assert!(fmi3.contains("declaredType=\"Mode\" min=\"1\" max=\"3\" start=\"2\"/>"));
    assert!(fmi3.contains("unit=\"N.m.s\" min=\"0.5\" max=\"2.0\" start=\"1.0\"/>"));
    for (v, xml) in [(FmiVersion::Fmi2, &fmi2), (FmiVersion::Fmi3, &fmi3)] {
        assert_eq!(
            compare_with_table::<probe::Probe>(xml, v),
            Vec::<String>::new()
        );
        // An integer range written the old way (as reals) is a disagreement, named.
        let old = xml.replace("min=\"1\" max=\"1000\"", "min=\"1.0\" max=\"1000.0\"");
        assert_eq!(
            compare_with_table::<probe::Probe>(&old, v),
            [
                "`n`: min is Some(\"1\") in the code but Some(\"1.0\") in the XML",
                "`n`: max is Some(\"1000\") in the code but Some(\"1000.0\") in the XML"
            ]
        );
    }
    // The unit is defined with its SI exponents: N·m·s = kg·m²·s⁻¹.
    assert!(fmi3.contains("<Unit name=\"N.m.s\">\n      <BaseUnit kg=\"1\" m=\"2\" s=\"-1\"/>"));
}

#[test]
fn ranges_the_xml_cannot_state_are_table_errors_naming_the_variable() {
    let expected = [
        (1, "`n`: min = 0.5 is not a valid Int32 bound"),
        (2, "`n`: start 3 is outside its declared range [5, 1000]"),
        (3, "`x`: min 2 is above max 1"),
        (4, "`on`: a Boolean variable has no min"),
        (5, "`n`: max = 3000000000 is not a valid Int32 bound"),
    ];
    for (table, message) in expected {
        probe::TABLE.set(table);
        for v in [FmiVersion::Fmi2, FmiVersion::Fmi3] {
            assert_eq!(
                model_description::<probe::Probe>(v).unwrap_err(),
                message,
                "table {table}"
            );
        }
    }
    probe::TABLE.set(0);
}

/// SI base-unit exponents (kg, m, s, A, K, mol, cd, rad) of a unit name in the table's
/// syntax (`N.m.s/rad`, `kg.m2`, `1/s`), worked out from the symbols' definitions — an
/// independent check of every exponent row in `UNITS`.
fn si_exponents(unit: &str) -> [i8; 8] {
    fn symbol(s: &str) -> [i8; 8] {
        match s {
            "1" | "bit" => [0; 8],
            "kg" => [1, 0, 0, 0, 0, 0, 0, 0],
            "m" => [0, 1, 0, 0, 0, 0, 0, 0],
            "s" => [0, 0, 1, 0, 0, 0, 0, 0],
            "A" => [0, 0, 0, 1, 0, 0, 0, 0],
            "K" => [0, 0, 0, 0, 1, 0, 0, 0],
            "mol" => [0, 0, 0, 0, 0, 1, 0, 0],
            "cd" => [0, 0, 0, 0, 0, 0, 1, 0],
            "rad" => [0, 0, 0, 0, 0, 0, 0, 1],
            "Hz" => [0, 0, -1, 0, 0, 0, 0, 0],
            "N" => [1, 1, -2, 0, 0, 0, 0, 0],
            "J" => [1, 2, -2, 0, 0, 0, 0, 0],
            "W" => [1, 2, -3, 0, 0, 0, 0, 0],
            "V" => [1, 2, -3, -1, 0, 0, 0, 0],
            "Ohm" => [1, 2, -3, -2, 0, 0, 0, 0],
            "H" => [1, 2, -2, -2, 0, 0, 0, 0],
            other => panic!("unknown symbol `{other}`"),
        }
    }
    let mut e = [0i8; 8];
    let (num, den) = unit.split_once('/').unwrap_or((unit, ""));
    for (part, sign) in [(num, 1i8), (den, -1i8)] {
        for factor in part.split('.').filter(|f| !f.is_empty()) {
            let digits = factor.trim_start_matches(|c: char| c.is_ascii_alphabetic());
            let name = &factor[..factor.len() - digits.len()];
            let (name, power) = if name.is_empty() {
                (factor, 1) // "1"
            } else {
                (name, digits.parse::<i8>().unwrap_or(1))
            };
            for (acc, x) in e.iter_mut().zip(symbol(name)) {
                *acc += sign * power * x;
            }
        }
    }
    e
}

#[test]
fn every_unit_has_the_si_exponents_its_name_says() {
    assert_eq!(si_exponents("N.m.s/rad"), [1, 2, -1, 0, 0, 0, 0, -1]);
    assert_eq!(si_exponents("A.s2/rad"), [0, 0, 2, 1, 0, 0, 0, -1]);
    for u in fmu_export::variables::UNITS {
        assert_eq!(u.exponents, si_exponents(u.name), "unit `{}`", u.name);
    }
    for name in ["A.s/rad", "A/rad", "A.s2/rad", "N.m.s", "bit/s"] {
        assert!(
            fmu_export::variables::unit_info(name).is_some(),
            "`{name}` is defined"
        );
    }
}
