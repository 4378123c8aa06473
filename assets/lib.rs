//! Embedded model data of acoss, with provenance.
//!
//! Every file here is plain text (TOML) that names its seed document, table and mode for
//! every number and records each OCR resolution next to the number it resolved. The
//! crate only embeds the files; parsing and validation live in `acoss-analyses`.
#![forbid(unsafe_code)]

/// A text asset embedded in the binary.
#[derive(Debug, Clone, Copy)]
pub struct Asset {
    /// Short identifier used on the command line (e.g. `acoss2-advanced`).
    pub id: &'static str,
    /// Path of the file inside `assets/`, for messages and provenance.
    pub path: &'static str,
    /// The file's text.
    pub text: &'static str,
}

/// ACOSS II advanced (non-ILAS) concept: 21 flexible modes of Tables 6-3/6-4/6-8.
pub const ACOSS2_ADVANCED: Asset = Asset {
    id: "acoss2-advanced",
    path: "assets/models/acoss2-advanced.toml",
    text: include_str!("models/acoss2-advanced.toml"),
};

/// ACOSS II baseline (ILAS) concept: 14 modes of Tables 6-1a/b/c and 6-2.
pub const ACOSS2_BASELINE: Asset = Asset {
    id: "acoss2-baseline",
    path: "assets/models/acoss2-baseline.toml",
    text: include_str!("models/acoss2-baseline.toml"),
};

/// CASES boom stand-in, simulator, sensors and actuators (seed `002`).
pub const CASES_BOOM: Asset = Asset {
    id: "cases-boom",
    path: "assets/cases/cases-boom.toml",
    text: include_str!("cases/cases-boom.toml"),
};

/// Every embedded modal model.
pub const MODELS: &[Asset] = &[ACOSS2_ADVANCED, ACOSS2_BASELINE];

/// Printed values of ACOSS-16 Table 3-2 and the Section 2/3 equations behind it.
pub const TABLE_3_2_PRINTED: Asset = Asset {
    id: "table-3-2",
    path: "assets/printed/table-3-2.toml",
    text: include_str!("printed/table-3-2.toml"),
};

/// Printed errors of ACOSS-16 Tables 6-1a/b/c (baseline, single axes).
pub const TABLE_6_1_PRINTED: Asset = Asset {
    id: "table-6-1",
    path: "assets/printed/table-6-1.toml",
    text: include_str!("printed/table-6-1.toml"),
};

/// Printed errors of ACOSS-16 Table 6-2 (baseline, all axes).
pub const TABLE_6_2_PRINTED: Asset = Asset {
    id: "table-6-2",
    path: "assets/printed/table-6-2.toml",
    text: include_str!("printed/table-6-2.toml"),
};

/// Printed errors of ACOSS-16 Table 6-3 (advanced, approximate analysis).
pub const TABLE_6_3_PRINTED: Asset = Asset {
    id: "table-6-3",
    path: "assets/printed/table-6-3.toml",
    text: include_str!("printed/table-6-3.toml"),
};

/// Printed errors of ACOSS-16 Table 6-4 (advanced, exact analysis).
pub const TABLE_6_4_PRINTED: Asset = Asset {
    id: "table-6-4",
    path: "assets/printed/table-6-4.toml",
    text: include_str!("printed/table-6-4.toml"),
};

/// Printed worst cases of ACOSS-16 Tables 6-5, 6-6 and the percentages of Table 6-7.
pub const TABLES_6_5_6_7_PRINTED: Asset = Asset {
    id: "tables-6-5-6-7",
    path: "assets/printed/table-6-5-6-7.toml",
    text: include_str!("printed/table-6-5-6-7.toml"),
};

/// Printed results of the CASES paper (identification table, closed-loop and impulse claims).
pub const CASES_PRINTED: Asset = Asset {
    id: "cases-sid",
    path: "assets/printed/cases-sid.toml",
    text: include_str!("printed/cases-sid.toml"),
};

/// The printed identification-error tables (schema `acoss-printed-errors/1`).
pub const ERROR_TABLES_PRINTED: &[Asset] = &[
    TABLE_6_1_PRINTED,
    TABLE_6_2_PRINTED,
    TABLE_6_3_PRINTED,
    TABLE_6_4_PRINTED,
];

/// Looks up an embedded model by its id.
pub fn model(id: &str) -> Option<Asset> {
    MODELS.iter().copied().find(|a| a.id == id)
}

/// DejaVu Sans (Bitstream Vera licence, `assets/fonts/LICENSE-DejaVu.txt`), embedded so
/// that PNG figures render identically on machines without system fonts.
pub const FONT_SANS: &[u8] = include_bytes!("fonts/DejaVuSans.ttf");

/// Printed values of seed 001 (OCM) Tables 1–4 with their OCR resolutions.
pub const OCM_PRINTED: Asset = Asset {
    id: "ocm",
    path: "assets/printed/ocm.toml",
    text: include_str!("printed/ocm.toml"),
};
