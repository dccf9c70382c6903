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
