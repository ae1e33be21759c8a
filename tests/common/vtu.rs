//! A reader of binary VTU files written from the format's description alone ("VTK File
//! Formats", VTK User's Guide, 11th ed., XML formats: appended raw data, zlib blocks, each
//! array headed by `[blocks, block size, last block size (0 when full), compressed sizes]`
//! in the file's `header_type`), so the tests check kerf's writer against the format, not
//! against itself.

use std::io::Read;
use std::path::Path;

/// One data array: where it sits (`Points`, `PointData`, `CellData`, `Cells`), its VTK
/// type, components and values.
#[derive(Debug)]
pub struct VtuArray {
    pub section: String,
    pub name: String,
    pub vtk_type: String,
    pub components: usize,
    pub values: Vec<f64>,
}

#[derive(Debug)]
pub struct VtuFile {
    pub points: usize,
    pub cells: usize,
    pub arrays: Vec<VtuArray>,
}

impl VtuFile {
    pub fn array(&self, section: &str, name: &str) -> &VtuArray {
        self.arrays
            .iter()
            .find(|a| a.section == section && a.name == name)
            .unwrap_or_else(|| panic!("no {section} array '{name}'"))
    }
}

fn attribute<'a>(tag: &'a str, name: &str) -> Option<&'a str> {
    let key = format!(" {name}=\"");
    let start = tag.find(&key)? + key.len();
    let len = tag[start..].find('"')?;
    Some(&tag[start..start + len])
}

/// Reads `path`, checking every block's sizes against the header and every array's length
/// against the piece's point or cell count.
pub fn read(path: &Path) -> VtuFile {
    let bytes = std::fs::read(path).unwrap();
    let marker = b"<AppendedData encoding=\"raw\">";
    let at = bytes
        .windows(marker.len())
        .position(|w| w == marker)
        .expect("raw appended data");
    let xml = std::str::from_utf8(&bytes[..at]).unwrap();
    let underscore = at
        + marker.len()
        + bytes[at + marker.len()..]
            .iter()
            .position(|&b| b == b'_')
            .unwrap();
    let data = &bytes[underscore + 1..];
    let head = &xml[xml.find("<VTKFile").unwrap()..];
    let head = &head[..head.find('>').unwrap()];
    assert_eq!(attribute(head, "type"), Some("UnstructuredGrid"));
    assert_eq!(attribute(head, "byte_order"), Some("LittleEndian"));
    assert_eq!(attribute(head, "header_type"), Some("UInt64"));
    assert_eq!(attribute(head, "compressor"), Some("vtkZLibDataCompressor"));
    let piece = &xml[xml.find("<Piece").unwrap()..];
    let count = |name| attribute(piece, name).unwrap().parse::<usize>().unwrap();
    let (points, cells) = (count("NumberOfPoints"), count("NumberOfCells"));
    let u64_at = |o: usize| u64::from_le_bytes(data[o..o + 8].try_into().unwrap()) as usize;
    let mut arrays = Vec::new();
    let mut section = String::new();
    for tag in xml.split('<').skip(1) {
        let tag = tag.split('>').next().unwrap();
        let word = tag.split_whitespace().next().unwrap_or_default();
        if ["Points", "PointData", "CellData", "Cells"].contains(&word) {
            section = word.to_string();
        }
        if word != "DataArray" {
            continue;
        }
        assert_eq!(attribute(tag, "format"), Some("appended"), "{tag}");
        let offset: usize = attribute(tag, "offset").unwrap().parse().unwrap();
        let (blocks, block, last) = (u64_at(offset), u64_at(offset + 8), u64_at(offset + 16));
        let mut raw = Vec::new();
        let mut at = offset + 24 + 8 * blocks;
        for b in 0..blocks {
            let size = u64_at(offset + 24 + 8 * b);
            let mut out = Vec::new();
            flate2::read::ZlibDecoder::new(&data[at..at + size])
                .read_to_end(&mut out)
                .unwrap();
            let expected = if b + 1 == blocks && last != 0 {
                last
            } else {
                block
            };
            assert_eq!(out.len(), expected, "block {b} of {tag}");
            raw.extend(out);
            at += size;
        }
        let vtk_type = attribute(tag, "type").unwrap().to_string();
        let values: Vec<f64> = match vtk_type.as_str() {
            "Float32" => raw
                .chunks(4)
                .map(|c| f32::from_le_bytes(c.try_into().unwrap()) as f64)
                .collect(),
            "Float64" => raw
                .chunks(8)
                .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
                .collect(),
            "Int64" => raw
                .chunks(8)
                .map(|c| i64::from_le_bytes(c.try_into().unwrap()) as f64)
                .collect(),
            "UInt8" => raw.iter().map(|&b| b as f64).collect(),
            t => panic!("unexpected type {t}"),
        };
        let name = attribute(tag, "Name").unwrap().to_string();
        let components: usize =
            attribute(tag, "NumberOfComponents").map_or(1, |c| c.parse().unwrap());
        let rows = match (section.as_str(), name.as_str()) {
            ("Points" | "PointData", _) => Some(points),
            ("CellData", _) | ("Cells", "offsets" | "types") => Some(cells),
            _ => None,
        };
        if let Some(rows) = rows {
            assert_eq!(values.len(), rows * components, "{section} {name}");
        }
        arrays.push(VtuArray {
            section: section.clone(),
            name,
            vtk_type,
            components,
            values,
        });
    }
    VtuFile {
        points,
        cells,
        arrays,
    }
}
