//! Sweep outputs: values that hold commas (orientation lists, tables) stay one CSV field.

use tcpcal::report::sweep_table::csv_field;

#[test]
fn sweep_csv_fields_with_commas_round_trip() {
    let values = [
        "0.05",
        "[[-180.0, 0.0, -180.0], [0.0, 0.0, -180.0]]",
        "say \"hi\", then",
        "joint:free-radius",
    ];
    let line = values
        .iter()
        .map(|v| csv_field(v))
        .collect::<Vec<_>>()
        .join(",");
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .from_reader(line.as_bytes());
    let record = reader.records().next().unwrap().unwrap();
    assert_eq!(record.len(), values.len());
    for (got, want) in record.iter().zip(values) {
        assert_eq!(got, want);
    }
    // Plain values are written as they are.
    assert_eq!(csv_field("0.05"), "0.05");
}
