//! Colour maps for rendered maps: matplotlib's `viridis` and `cividis` for
//! magnitudes, and ColorBrewer's `RdBu` (reversed) for signed metrics.
//!
//! Every map is 256 entries, index 0 for the low end of the colour range and
//! 255 for the high end. [`Colormap::data`] holds the published values as
//! `f64` sRGB components (gamma-encoded, unitless, in `[0, 1]`);
//! [`Colormap::table`] holds the same colours as 8-bit sRGB code values, the
//! form the PNG writer and the colour bar need.
//!
//! The tables are exact copies of the published data, not fits: viridis and
//! cividis were written out of matplotlib's source by a script (see the end of
//! this file), and the diverging map is built here, at compile time, from
//! ColorBrewer's 11 published colours with the same arithmetic as matplotlib.
//! The tests pin each table to a hash of matplotlib's own arrays, so a map
//! drawn here is the map a reader knows from matplotlib.
//!
//! # Why these maps
//!
//! * viridis and cividis are perceptually uniform and rise monotonically in
//!   lightness (CIE L\*), so equal steps in a metric look like equal steps
//!   in colour, in print, in greyscale and to readers with red-green colour
//!   vision deficiency (cividis is optimised to look nearly the same to them).
//! * A signed metric (a margin, an error, a difference between two runs)
//!   needs a *diverging* map: zero near white, the two signs in two hues of
//!   matching lightness. ColorBrewer's RdBu is the widely used such scheme;
//!   its red and blue arms stay distinct under red-green colour vision
//!   deficiency. It is used reversed, so that negative values are blue and
//!   positive values red.
//!
//! # 8-bit values: rounded, not truncated
//!
//! `table()[i][c]` is `floor(data()[i][c] * 255 + 0.5)` evaluated in `f64`
//! (round half up, the nearest 8-bit code value to the published colour).
//! matplotlib itself truncates when asked for bytes
//! (`Colormap.__call__(bytes=True)` casts `lut * 255` to `uint8`), which
//! darkens most entries by one code value (229 of viridis' 256 entries and
//! 217 of cividis' differ in some channel). We round because the 8-bit value
//! stands for the sRGB colour the float denotes, and the nearest code is the
//! faithful one; the result equals matplotlib's
//! `(cmap(np.arange(256) / 255) * 255).round()` for all three maps (no
//! channel of these tables lies on an exact .5 tie, so half-up and numpy's
//! half-even rounding agree).
//!
//! # Lookup
//!
//! [`Colormap::index`] maps a normalised value `t` to an entry as matplotlib
//! does for a 256-entry map: `floor(t * 256)`, with `t = 1` giving 255;
//! values below 0 or above 1 take the end entries (matplotlib's default
//! under/over colours) and `NaN` has no entry (matplotlib's "bad" colour).
//! So `t = i / 255` gives entry `i` exactly, for every `i`.
//!
//! # Sources
//!
//! * viridis and cividis: `_viridis_data` and `_cividis_data` in matplotlib
//!   3.11.2, `lib/matplotlib/_cm_listed.py`, copied digit for digit (six
//!   decimals, as published). viridis is by Stéfan van der Walt and Nathaniel
//!   J. Smith (with Eric Firing), 2015; cividis by Jamie R. Nuñez,
//!   Christopher R. Anderton and Ryan S. Renslow, "Optimizing colormaps with
//!   consideration for color vision deficiency to enable accurate
//!   interpretation of scientific data", PLoS ONE 13(7): e0199239, 2018,
//!   <https://doi.org/10.1371/journal.pone.0199239> (added to matplotlib 2.2
//!   by its first author).
//! * RdBu: Cynthia Brewer, ColorBrewer, <https://colorbrewer2.org/>, the
//!   11-class scheme `#67001f` ... `#053061`; matplotlib's `_RdBu_data` in
//!   `lib/matplotlib/_cm.py` holds the same 11 colours as `byte / 255`
//!   floats ("RGB values taken from Brewer's Excel sheet, divided by 255").
//!
//! Licences, as checked: `_cm_listed.py` itself carries no licence or
//! attribution comment, and matplotlib's `LICENSE/` directory has no file for
//! viridis or cividis (they ship under matplotlib's own PSF-style licence).
//! The CC0 dedication of viridis is upstream, in the BIDS/colormap
//! repository where the maps were designed (`LICENSE.txt`: "mpl-colormaps by
//! Nathaniel Smith & Stefan van der Walt ... waived all copyright ... CC0";
//! `colormaps.py`: "released under the CC0 license / public domain
//! dedication"). For cividis, the PLoS ONE article states that it is
//! "free of all copyright, and may
//! be freely reproduced, distributed, transmitted, modified, built upon, or
//! otherwise used", the wording PLOS uses for articles under the CC0 public
//! domain dedication.
//! ColorBrewer's colours are under the Apache License 2.0
//! (`LICENSE/LICENSE_COLORBREWER` in matplotlib: copyright 2002 Cynthia
//! Brewer, Mark Harrower and The Pennsylvania State University), whose
//! retained Apache-1.1 text asks for the acknowledgement: This product
//! includes color specifications and designs developed by Cynthia Brewer
//! (<http://colorbrewer.org/>).
#![warn(missing_docs)]

/// A colormap: 256 sRGB entries.
///
/// Index 0 is the low end of the colour range, 255 the high end. The
/// sequential maps ([`Viridis`](Colormap::Viridis),
/// [`Cividis`](Colormap::Cividis)) run dark to light; the
/// [`Diverging`](Colormap::Diverging) map runs blue (negative) through
/// near-white (zero, at the middle of a range symmetric about zero) to red
/// (positive).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Colormap {
    /// matplotlib's `viridis` (its default map): dark blue-violet through
    /// green to yellow, perceptually uniform. The default because it reads
    /// well for any magnitude, in colour and in greyscale.
    #[default]
    Viridis,
    /// matplotlib's `cividis`: dark blue through grey to yellow, perceptually
    /// uniform and optimised to look nearly the same to readers with
    /// red-green colour vision deficiency.
    Cividis,
    /// ColorBrewer's 11-class `RdBu`, reversed (matplotlib's `RdBu_r`), for
    /// signed metrics that are unstable above zero (a growth rate): entry 0 is
    /// `#053061` (dark blue), the middle is `#f7f7f7` (near-white) and entry 255
    /// is `#67001f` (dark red). Name `"rdbu_r"`; `"diverging"` is accepted too.
    Diverging,
    /// ColorBrewer's 11-class `RdBu` in its own order (matplotlib's `RdBu`), for
    /// signed metrics that are unstable below zero (a damping ratio): entry 0 is
    /// `#67001f` (dark red), entry 255 `#053061` (dark blue). With it red means
    /// "unstable" on a damping ratio's map as on a growth rate's. Name `"rdbu"`.
    DivergingRedLow,
}

impl Colormap {
    /// Every colormap, in declaration order (the default first).
    pub const ALL: [Colormap; 4] = [
        Colormap::Viridis,
        Colormap::Cividis,
        Colormap::Diverging,
        Colormap::DivergingRedLow,
    ];

    /// The lower-case name: `"viridis"`, `"cividis"`, `"rdbu_r"` or `"rdbu"`
    /// (the names matplotlib uses, so that a reader can reproduce a figure
    /// there: `"rdbu_r"` is blue below and red above, `"rdbu"` the other way).
    pub fn name(self) -> &'static str {
        match self {
            Colormap::Viridis => "viridis",
            Colormap::Cividis => "cividis",
            Colormap::Diverging => "rdbu_r",
            Colormap::DivergingRedLow => "rdbu",
        }
    }

    /// The colormap named `s`, ignoring ASCII case: `"viridis"`, `"cividis"`,
    /// `"rdbu_r"` (or `"diverging"`) for [`Colormap::Diverging`], `"rdbu"` for
    /// [`Colormap::DivergingRedLow`]. `None` for any other name (see
    /// [`Colormap::names`] for the error message).
    pub fn from_name(s: &str) -> Option<Colormap> {
        if s.eq_ignore_ascii_case("diverging") {
            return Some(Colormap::Diverging);
        }
        Colormap::ALL
            .into_iter()
            .find(|c| c.name().eq_ignore_ascii_case(s))
    }

    /// The accepted names, for error messages:
    /// `"viridis, cividis, rdbu_r (diverging), rdbu"`.
    pub fn names() -> &'static str {
        "viridis, cividis, rdbu_r (diverging), rdbu"
    }

    /// The 256 entries as 8-bit sRGB code values `[r, g, b]`: each channel
    /// of [`Colormap::data`] times 255, rounded to nearest (half up), not
    /// truncated as matplotlib's `bytes=True` does (see the module docs).
    pub fn table(self) -> &'static [[u8; 3]; 256] {
        match self {
            Colormap::Viridis => &VIRIDIS_U8,
            Colormap::Cividis => &CIVIDIS_U8,
            Colormap::Diverging => &RDBU_R_U8,
            Colormap::DivergingRedLow => &RDBU_U8,
        }
    }

    /// Whether this map is diverging (meant for signed values, with zero at
    /// the middle of a colour range symmetric about zero) rather than
    /// sequential.
    pub fn is_diverging(self) -> bool {
        matches!(self, Colormap::Diverging | Colormap::DivergingRedLow)
    }

    /// Entry for a normalised value t in [0, 1]: index = floor(t * 256)
    /// clamped to 0..=255 (matplotlib's lookup for N = 256); NaN -> None.
    ///
    /// `t = 1` gives 255 and `t = i / 255` gives `i`; values below 0 (or
    /// `-inf`) give 0 and values above 1 (or `+inf`) give 255, as
    /// matplotlib's default under/over colours are the end entries.
    pub fn index(t: f64) -> Option<usize> {
        if t.is_nan() {
            return None;
        }
        let x = (t * 256.0).floor();
        Some(if x <= 0.0 {
            0
        } else if x >= 255.0 {
            255
        } else {
            x as usize
        })
    }

    /// The 8-bit sRGB colour for a normalised value `t`:
    /// `table()[index(t)]`, or `None` for `NaN` (the caller picks the
    /// no-data colour).
    pub fn lookup(self, t: f64) -> Option<[u8; 3]> {
        Colormap::index(t).map(|i| self.table()[i])
    }

    /// The published f64 data (for tests and the GPU upload).
    ///
    /// sRGB components (gamma-encoded, unitless) in `[0, 1]`: matplotlib's
    /// `_viridis_data` / `_cividis_data` as published, and for the
    /// diverging map the 256-entry interpolation of ColorBrewer's RdBu that
    /// `LinearSegmentedColormap.from_list(N=256)` computes, bit for bit.
    pub fn data(self) -> &'static [[f64; 3]; 256] {
        match self {
            Colormap::Viridis => &VIRIDIS,
            Colormap::Cividis => &CIVIDIS,
            Colormap::Diverging => &RDBU_R,
            Colormap::DivergingRedLow => &RDBU,
        }
    }
}

// ---------------------------------------------------------------------------
// 8-bit tables, derived at compile time
// ---------------------------------------------------------------------------

/// `floor(v * 255 + 0.5)` in `f64`, clamped to `0..=255` (`NaN` gives 0):
/// round half up to the nearest 8-bit code value.
///
/// matplotlib truncates instead (`(lut * 255).astype(uint8)` in
/// `Colormap.__call__(bytes=True)`); we round, since the 8-bit value stands
/// for the sRGB colour `v` denotes and the nearest code is the faithful one.
const fn unit_to_u8(v: f64) -> u8 {
    let x = v * 255.0 + 0.5;
    if x.is_nan() || x <= 0.0 {
        0
    } else if x >= 255.0 {
        255
    } else {
        x as u8 // truncation of a positive value: the floor
    }
}

/// [`unit_to_u8`] applied to every channel of a 256-entry table.
const fn to_u8_table(data: &[[f64; 3]; 256]) -> [[u8; 3]; 256] {
    let mut out = [[0u8; 3]; 256];
    let mut i = 0;
    while i < 256 {
        let mut c = 0;
        while c < 3 {
            out[i][c] = unit_to_u8(data[i][c]);
            c += 1;
        }
        i += 1;
    }
    out
}

static VIRIDIS_U8: [[u8; 3]; 256] = to_u8_table(&VIRIDIS_DATA);
static CIVIDIS_U8: [[u8; 3]; 256] = to_u8_table(&CIVIDIS_DATA);
static RDBU_R_U8: [[u8; 3]; 256] = to_u8_table(&RDBU_R_DATA);
static RDBU_U8: [[u8; 3]; 256] = to_u8_table(&RDBU_DATA);

static VIRIDIS: [[f64; 3]; 256] = VIRIDIS_DATA;
static CIVIDIS: [[f64; 3]; 256] = CIVIDIS_DATA;
static RDBU_R: [[f64; 3]; 256] = RDBU_R_DATA;
static RDBU: [[f64; 3]; 256] = RDBU_DATA;

// ---------------------------------------------------------------------------
// Diverging map: ColorBrewer RdBu, 11 classes, reversed, 256 entries
// ---------------------------------------------------------------------------

/// ColorBrewer's 11-class RdBu as published (colorbrewer2.org), in its own
/// order, red end first: `#67001f #b2182b #d6604d #f4a582 #fddbc7 #f7f7f7
/// #d1e5f0 #92c5de #4393c3 #2166ac #053061`. 8-bit sRGB. matplotlib's
/// `_RdBu_data` is exactly these bytes divided by 255.
const RDBU_11: [[u8; 3]; 11] = [
    [0x67, 0x00, 0x1f],
    [0xb2, 0x18, 0x2b],
    [0xd6, 0x60, 0x4d],
    [0xf4, 0xa5, 0x82],
    [0xfd, 0xdb, 0xc7],
    [0xf7, 0xf7, 0xf7],
    [0xd1, 0xe5, 0xf0],
    [0x92, 0xc5, 0xde],
    [0x43, 0x93, 0xc3],
    [0x21, 0x66, 0xac],
    [0x05, 0x30, 0x61],
];

/// RdBu over 256 entries as matplotlib's
/// `LinearSegmentedColormap.from_list("rdbu", data, N=256)` builds it, with
/// `data = _RdBu_data[::-1]` (blue first, `reversed`: our `rdbu_r`) or
/// `_RdBu_data` (red first: matplotlib's registered `RdBu`, our `rdbu`): control colour `k` (of 11, byte / 255) at `x = k / 10`, entry
/// `i` at `x = i / 255`, linear interpolation in sRGB between the two
/// neighbouring control colours.
///
/// The operations follow matplotlib's `_create_lookup_table` (and numpy's
/// `linspace`) one for one, so that the `f64` results are identical to its,
/// not merely close: `vals[k] = k * (1 / 10)` (1 exactly for the last),
/// `x = vals * 255`, `xind = 255 * (i * (1 / 255))`, `k` = the first control
/// with `x[k] >= xind` (`searchsorted`), then `d = (xind - x[k-1]) / (x[k] -
/// x[k-1])` and `d * (y[k] - y[k-1]) + y[k-1]`, clipped to `[0, 1]`; the end
/// entries are the end colours. (matplotlib's registered `RdBu_r` reverses
/// the forward map's breakpoints as `1 - x`, which moves some values by up
/// to 4.4e-16; the 8-bit tables are the same.)
const fn rdbu_256(reversed: bool) -> [[f64; 3]; 256] {
    let mut y = [[0.0f64; 3]; 11];
    let mut x = [0.0f64; 11];
    let mut k = 0;
    while k < 11 {
        let mut c = 0;
        while c < 3 {
            y[k][c] = RDBU_11[if reversed { 10 - k } else { k }][c] as f64 / 255.0;
            c += 1;
        }
        let vals = if k == 10 {
            1.0
        } else {
            k as f64 * (1.0 / 10.0)
        };
        x[k] = vals * 255.0;
        k += 1;
    }
    let mut out = [[0.0f64; 3]; 256];
    out[0] = y[0];
    out[255] = y[10];
    let mut i = 1;
    while i < 255 {
        let xind = 255.0 * (i as f64 * (1.0 / 255.0));
        let mut k = 0;
        while x[k] < xind {
            k += 1;
        }
        let d = (xind - x[k - 1]) / (x[k] - x[k - 1]);
        let mut c = 0;
        while c < 3 {
            let v = d * (y[k][c] - y[k - 1][c]) + y[k - 1][c];
            out[i][c] = if v < 0.0 {
                0.0
            } else if v > 1.0 {
                1.0
            } else {
                v
            };
            c += 1;
        }
        i += 1;
    }
    out
}

const RDBU_R_DATA: [[f64; 3]; 256] = rdbu_256(true);
const RDBU_DATA: [[f64; 3]; 256] = rdbu_256(false);

// ---------------------------------------------------------------------------
// Published data: matplotlib 3.11.2, lib/matplotlib/_cm_listed.py
// ---------------------------------------------------------------------------

/// matplotlib's `_viridis_data`, copied digit for digit (matplotlib
/// 3.11.2, `lib/matplotlib/_cm_listed.py`). sRGB components in `[0, 1]`.
const VIRIDIS_DATA: [[f64; 3]; 256] = [
    // 0
    [0.267004, 0.004874, 0.329415],
    [0.268510, 0.009605, 0.335427],
    [0.269944, 0.014625, 0.341379],
    [0.271305, 0.019942, 0.347269],
    [0.272594, 0.025563, 0.353093],
    [0.273809, 0.031497, 0.358853],
    [0.274952, 0.037752, 0.364543],
    [0.276022, 0.044167, 0.370164],
    [0.277018, 0.050344, 0.375715],
    [0.277941, 0.056324, 0.381191],
    [0.278791, 0.062145, 0.386592],
    [0.279566, 0.067836, 0.391917],
    [0.280267, 0.073417, 0.397163],
    [0.280894, 0.078907, 0.402329],
    [0.281446, 0.084320, 0.407414],
    [0.281924, 0.089666, 0.412415],
    [0.282327, 0.094955, 0.417331],
    [0.282656, 0.100196, 0.422160],
    [0.282910, 0.105393, 0.426902],
    [0.283091, 0.110553, 0.431554],
    [0.283197, 0.115680, 0.436115],
    [0.283229, 0.120777, 0.440584],
    [0.283187, 0.125848, 0.444960],
    [0.283072, 0.130895, 0.449241],
    [0.282884, 0.135920, 0.453427],
    [0.282623, 0.140926, 0.457517],
    [0.282290, 0.145912, 0.461510],
    [0.281887, 0.150881, 0.465405],
    [0.281412, 0.155834, 0.469201],
    [0.280868, 0.160771, 0.472899],
    [0.280255, 0.165693, 0.476498],
    [0.279574, 0.170599, 0.479997],
    // 32
    [0.278826, 0.175490, 0.483397],
    [0.278012, 0.180367, 0.486697],
    [0.277134, 0.185228, 0.489898],
    [0.276194, 0.190074, 0.493001],
    [0.275191, 0.194905, 0.496005],
    [0.274128, 0.199721, 0.498911],
    [0.273006, 0.204520, 0.501721],
    [0.271828, 0.209303, 0.504434],
    [0.270595, 0.214069, 0.507052],
    [0.269308, 0.218818, 0.509577],
    [0.267968, 0.223549, 0.512008],
    [0.266580, 0.228262, 0.514349],
    [0.265145, 0.232956, 0.516599],
    [0.263663, 0.237631, 0.518762],
    [0.262138, 0.242286, 0.520837],
    [0.260571, 0.246922, 0.522828],
    [0.258965, 0.251537, 0.524736],
    [0.257322, 0.256130, 0.526563],
    [0.255645, 0.260703, 0.528312],
    [0.253935, 0.265254, 0.529983],
    [0.252194, 0.269783, 0.531579],
    [0.250425, 0.274290, 0.533103],
    [0.248629, 0.278775, 0.534556],
    [0.246811, 0.283237, 0.535941],
    [0.244972, 0.287675, 0.537260],
    [0.243113, 0.292092, 0.538516],
    [0.241237, 0.296485, 0.539709],
    [0.239346, 0.300855, 0.540844],
    [0.237441, 0.305202, 0.541921],
    [0.235526, 0.309527, 0.542944],
    [0.233603, 0.313828, 0.543914],
    [0.231674, 0.318106, 0.544834],
    // 64
    [0.229739, 0.322361, 0.545706],
    [0.227802, 0.326594, 0.546532],
    [0.225863, 0.330805, 0.547314],
    [0.223925, 0.334994, 0.548053],
    [0.221989, 0.339161, 0.548752],
    [0.220057, 0.343307, 0.549413],
    [0.218130, 0.347432, 0.550038],
    [0.216210, 0.351535, 0.550627],
    [0.214298, 0.355619, 0.551184],
    [0.212395, 0.359683, 0.551710],
    [0.210503, 0.363727, 0.552206],
    [0.208623, 0.367752, 0.552675],
    [0.206756, 0.371758, 0.553117],
    [0.204903, 0.375746, 0.553533],
    [0.203063, 0.379716, 0.553925],
    [0.201239, 0.383670, 0.554294],
    [0.199430, 0.387607, 0.554642],
    [0.197636, 0.391528, 0.554969],
    [0.195860, 0.395433, 0.555276],
    [0.194100, 0.399323, 0.555565],
    [0.192357, 0.403199, 0.555836],
    [0.190631, 0.407061, 0.556089],
    [0.188923, 0.410910, 0.556326],
    [0.187231, 0.414746, 0.556547],
    [0.185556, 0.418570, 0.556753],
    [0.183898, 0.422383, 0.556944],
    [0.182256, 0.426184, 0.557120],
    [0.180629, 0.429975, 0.557282],
    [0.179019, 0.433756, 0.557430],
    [0.177423, 0.437527, 0.557565],
    [0.175841, 0.441290, 0.557685],
    [0.174274, 0.445044, 0.557792],
    // 96
    [0.172719, 0.448791, 0.557885],
    [0.171176, 0.452530, 0.557965],
    [0.169646, 0.456262, 0.558030],
    [0.168126, 0.459988, 0.558082],
    [0.166617, 0.463708, 0.558119],
    [0.165117, 0.467423, 0.558141],
    [0.163625, 0.471133, 0.558148],
    [0.162142, 0.474838, 0.558140],
    [0.160665, 0.478540, 0.558115],
    [0.159194, 0.482237, 0.558073],
    [0.157729, 0.485932, 0.558013],
    [0.156270, 0.489624, 0.557936],
    [0.154815, 0.493313, 0.557840],
    [0.153364, 0.497000, 0.557724],
    [0.151918, 0.500685, 0.557587],
    [0.150476, 0.504369, 0.557430],
    [0.149039, 0.508051, 0.557250],
    [0.147607, 0.511733, 0.557049],
    [0.146180, 0.515413, 0.556823],
    [0.144759, 0.519093, 0.556572],
    [0.143343, 0.522773, 0.556295],
    [0.141935, 0.526453, 0.555991],
    [0.140536, 0.530132, 0.555659],
    [0.139147, 0.533812, 0.555298],
    [0.137770, 0.537492, 0.554906],
    [0.136408, 0.541173, 0.554483],
    [0.135066, 0.544853, 0.554029],
    [0.133743, 0.548535, 0.553541],
    [0.132444, 0.552216, 0.553018],
    [0.131172, 0.555899, 0.552459],
    [0.129933, 0.559582, 0.551864],
    [0.128729, 0.563265, 0.551229],
    // 128
    [0.127568, 0.566949, 0.550556],
    [0.126453, 0.570633, 0.549841],
    [0.125394, 0.574318, 0.549086],
    [0.124395, 0.578002, 0.548287],
    [0.123463, 0.581687, 0.547445],
    [0.122606, 0.585371, 0.546557],
    [0.121831, 0.589055, 0.545623],
    [0.121148, 0.592739, 0.544641],
    [0.120565, 0.596422, 0.543611],
    [0.120092, 0.600104, 0.542530],
    [0.119738, 0.603785, 0.541400],
    [0.119512, 0.607464, 0.540218],
    [0.119423, 0.611141, 0.538982],
    [0.119483, 0.614817, 0.537692],
    [0.119699, 0.618490, 0.536347],
    [0.120081, 0.622161, 0.534946],
    [0.120638, 0.625828, 0.533488],
    [0.121380, 0.629492, 0.531973],
    [0.122312, 0.633153, 0.530398],
    [0.123444, 0.636809, 0.528763],
    [0.124780, 0.640461, 0.527068],
    [0.126326, 0.644107, 0.525311],
    [0.128087, 0.647749, 0.523491],
    [0.130067, 0.651384, 0.521608],
    [0.132268, 0.655014, 0.519661],
    [0.134692, 0.658636, 0.517649],
    [0.137339, 0.662252, 0.515571],
    [0.140210, 0.665859, 0.513427],
    [0.143303, 0.669459, 0.511215],
    [0.146616, 0.673050, 0.508936],
    [0.150148, 0.676631, 0.506589],
    [0.153894, 0.680203, 0.504172],
    // 160
    [0.157851, 0.683765, 0.501686],
    [0.162016, 0.687316, 0.499129],
    [0.166383, 0.690856, 0.496502],
    [0.170948, 0.694384, 0.493803],
    [0.175707, 0.697900, 0.491033],
    [0.180653, 0.701402, 0.488189],
    [0.185783, 0.704891, 0.485273],
    [0.191090, 0.708366, 0.482284],
    [0.196571, 0.711827, 0.479221],
    [0.202219, 0.715272, 0.476084],
    [0.208030, 0.718701, 0.472873],
    [0.214000, 0.722114, 0.469588],
    [0.220124, 0.725509, 0.466226],
    [0.226397, 0.728888, 0.462789],
    [0.232815, 0.732247, 0.459277],
    [0.239374, 0.735588, 0.455688],
    [0.246070, 0.738910, 0.452024],
    [0.252899, 0.742211, 0.448284],
    [0.259857, 0.745492, 0.444467],
    [0.266941, 0.748751, 0.440573],
    [0.274149, 0.751988, 0.436601],
    [0.281477, 0.755203, 0.432552],
    [0.288921, 0.758394, 0.428426],
    [0.296479, 0.761561, 0.424223],
    [0.304148, 0.764704, 0.419943],
    [0.311925, 0.767822, 0.415586],
    [0.319809, 0.770914, 0.411152],
    [0.327796, 0.773980, 0.406640],
    [0.335885, 0.777018, 0.402049],
    [0.344074, 0.780029, 0.397381],
    [0.352360, 0.783011, 0.392636],
    [0.360741, 0.785964, 0.387814],
    // 192
    [0.369214, 0.788888, 0.382914],
    [0.377779, 0.791781, 0.377939],
    [0.386433, 0.794644, 0.372886],
    [0.395174, 0.797475, 0.367757],
    [0.404001, 0.800275, 0.362552],
    [0.412913, 0.803041, 0.357269],
    [0.421908, 0.805774, 0.351910],
    [0.430983, 0.808473, 0.346476],
    [0.440137, 0.811138, 0.340967],
    [0.449368, 0.813768, 0.335384],
    [0.458674, 0.816363, 0.329727],
    [0.468053, 0.818921, 0.323998],
    [0.477504, 0.821444, 0.318195],
    [0.487026, 0.823929, 0.312321],
    [0.496615, 0.826376, 0.306377],
    [0.506271, 0.828786, 0.300362],
    [0.515992, 0.831158, 0.294279],
    [0.525776, 0.833491, 0.288127],
    [0.535621, 0.835785, 0.281908],
    [0.545524, 0.838039, 0.275626],
    [0.555484, 0.840254, 0.269281],
    [0.565498, 0.842430, 0.262877],
    [0.575563, 0.844566, 0.256415],
    [0.585678, 0.846661, 0.249897],
    [0.595839, 0.848717, 0.243329],
    [0.606045, 0.850733, 0.236712],
    [0.616293, 0.852709, 0.230052],
    [0.626579, 0.854645, 0.223353],
    [0.636902, 0.856542, 0.216620],
    [0.647257, 0.858400, 0.209861],
    [0.657642, 0.860219, 0.203082],
    [0.668054, 0.861999, 0.196293],
    // 224
    [0.678489, 0.863742, 0.189503],
    [0.688944, 0.865448, 0.182725],
    [0.699415, 0.867117, 0.175971],
    [0.709898, 0.868751, 0.169257],
    [0.720391, 0.870350, 0.162603],
    [0.730889, 0.871916, 0.156029],
    [0.741388, 0.873449, 0.149561],
    [0.751884, 0.874951, 0.143228],
    [0.762373, 0.876424, 0.137064],
    [0.772852, 0.877868, 0.131109],
    [0.783315, 0.879285, 0.125405],
    [0.793760, 0.880678, 0.120005],
    [0.804182, 0.882046, 0.114965],
    [0.814576, 0.883393, 0.110347],
    [0.824940, 0.884720, 0.106217],
    [0.835270, 0.886029, 0.102646],
    [0.845561, 0.887322, 0.099702],
    [0.855810, 0.888601, 0.097452],
    [0.866013, 0.889868, 0.095953],
    [0.876168, 0.891125, 0.095250],
    [0.886271, 0.892374, 0.095374],
    [0.896320, 0.893616, 0.096335],
    [0.906311, 0.894855, 0.098125],
    [0.916242, 0.896091, 0.100717],
    [0.926106, 0.897330, 0.104071],
    [0.935904, 0.898570, 0.108131],
    [0.945636, 0.899815, 0.112838],
    [0.955300, 0.901065, 0.118128],
    [0.964894, 0.902323, 0.123941],
    [0.974417, 0.903590, 0.130215],
    [0.983868, 0.904867, 0.136897],
    [0.993248, 0.906157, 0.143936],
];

/// matplotlib's `_cividis_data`, copied digit for digit (matplotlib
/// 3.11.2, `lib/matplotlib/_cm_listed.py`). sRGB components in `[0, 1]`.
const CIVIDIS_DATA: [[f64; 3]; 256] = [
    // 0
    [0.000000, 0.135112, 0.304751],
    [0.000000, 0.138068, 0.311105],
    [0.000000, 0.141013, 0.317579],
    [0.000000, 0.143951, 0.323982],
    [0.000000, 0.146877, 0.330479],
    [0.000000, 0.149791, 0.337065],
    [0.000000, 0.152673, 0.343704],
    [0.000000, 0.155377, 0.350500],
    [0.000000, 0.157932, 0.357521],
    [0.000000, 0.160495, 0.364534],
    [0.000000, 0.163058, 0.371608],
    [0.000000, 0.165621, 0.378769],
    [0.000000, 0.168204, 0.385902],
    [0.000000, 0.170800, 0.393100],
    [0.000000, 0.173420, 0.400353],
    [0.000000, 0.176082, 0.407577],
    [0.000000, 0.178802, 0.414764],
    [0.000000, 0.181610, 0.421859],
    [0.000000, 0.184550, 0.428802],
    [0.000000, 0.186915, 0.435532],
    [0.000000, 0.188769, 0.439563],
    [0.000000, 0.190950, 0.441085],
    [0.000000, 0.193366, 0.441561],
    [0.003602, 0.195911, 0.441564],
    [0.017852, 0.198528, 0.441248],
    [0.032110, 0.201199, 0.440785],
    [0.046205, 0.203903, 0.440196],
    [0.058378, 0.206629, 0.439531],
    [0.068968, 0.209372, 0.438863],
    [0.078624, 0.212122, 0.438105],
    [0.087465, 0.214879, 0.437342],
    [0.095645, 0.217643, 0.436593],
    // 32
    [0.103401, 0.220406, 0.435790],
    [0.110658, 0.223170, 0.435067],
    [0.117612, 0.225935, 0.434308],
    [0.124291, 0.228697, 0.433547],
    [0.130669, 0.231458, 0.432840],
    [0.136830, 0.234216, 0.432148],
    [0.142852, 0.236972, 0.431404],
    [0.148638, 0.239724, 0.430752],
    [0.154261, 0.242475, 0.430120],
    [0.159733, 0.245221, 0.429528],
    [0.165113, 0.247965, 0.428908],
    [0.170362, 0.250707, 0.428325],
    [0.175490, 0.253444, 0.427790],
    [0.180503, 0.256180, 0.427299],
    [0.185453, 0.258914, 0.426788],
    [0.190303, 0.261644, 0.426329],
    [0.195057, 0.264372, 0.425924],
    [0.199764, 0.267099, 0.425497],
    [0.204385, 0.269823, 0.425126],
    [0.208926, 0.272546, 0.424809],
    [0.213431, 0.275266, 0.424480],
    [0.217863, 0.277985, 0.424206],
    [0.222264, 0.280702, 0.423914],
    [0.226598, 0.283419, 0.423678],
    [0.230871, 0.286134, 0.423498],
    [0.235120, 0.288848, 0.423304],
    [0.239312, 0.291562, 0.423167],
    [0.243485, 0.294274, 0.423014],
    [0.247605, 0.296986, 0.422917],
    [0.251675, 0.299698, 0.422873],
    [0.255731, 0.302409, 0.422814],
    [0.259740, 0.305120, 0.422810],
    // 64
    [0.263738, 0.307831, 0.422789],
    [0.267693, 0.310542, 0.422821],
    [0.271639, 0.313253, 0.422837],
    [0.275513, 0.315965, 0.422979],
    [0.279411, 0.318677, 0.423031],
    [0.283240, 0.321390, 0.423211],
    [0.287065, 0.324103, 0.423373],
    [0.290884, 0.326816, 0.423517],
    [0.294669, 0.329531, 0.423716],
    [0.298421, 0.332247, 0.423973],
    [0.302169, 0.334963, 0.424213],
    [0.305886, 0.337681, 0.424512],
    [0.309601, 0.340399, 0.424790],
    [0.313287, 0.343120, 0.425120],
    [0.316941, 0.345842, 0.425512],
    [0.320595, 0.348565, 0.425889],
    [0.324250, 0.351289, 0.426250],
    [0.327875, 0.354016, 0.426670],
    [0.331474, 0.356744, 0.427144],
    [0.335073, 0.359474, 0.427605],
    [0.338673, 0.362206, 0.428053],
    [0.342246, 0.364939, 0.428559],
    [0.345793, 0.367676, 0.429127],
    [0.349341, 0.370414, 0.429685],
    [0.352892, 0.373153, 0.430226],
    [0.356418, 0.375896, 0.430823],
    [0.359916, 0.378641, 0.431501],
    [0.363446, 0.381388, 0.432075],
    [0.366923, 0.384139, 0.432796],
    [0.370430, 0.386890, 0.433428],
    [0.373884, 0.389646, 0.434209],
    [0.377371, 0.392404, 0.434890],
    // 96
    [0.380830, 0.395164, 0.435653],
    [0.384268, 0.397928, 0.436475],
    [0.387705, 0.400694, 0.437305],
    [0.391151, 0.403464, 0.438096],
    [0.394568, 0.406236, 0.438986],
    [0.397991, 0.409011, 0.439848],
    [0.401418, 0.411790, 0.440708],
    [0.404820, 0.414572, 0.441642],
    [0.408226, 0.417357, 0.442570],
    [0.411607, 0.420145, 0.443577],
    [0.414992, 0.422937, 0.444578],
    [0.418383, 0.425733, 0.445560],
    [0.421748, 0.428531, 0.446640],
    [0.425120, 0.431334, 0.447692],
    [0.428462, 0.434140, 0.448864],
    [0.431817, 0.436950, 0.449982],
    [0.435168, 0.439763, 0.451134],
    [0.438504, 0.442580, 0.452341],
    [0.441810, 0.445402, 0.453659],
    [0.445148, 0.448226, 0.454885],
    [0.448447, 0.451053, 0.456264],
    [0.451759, 0.453887, 0.457582],
    [0.455072, 0.456718, 0.458976],
    [0.458366, 0.459552, 0.460457],
    [0.461616, 0.462405, 0.461969],
    [0.464947, 0.465241, 0.463395],
    [0.468254, 0.468083, 0.464908],
    [0.471501, 0.470960, 0.466357],
    [0.474812, 0.473832, 0.467681],
    [0.478186, 0.476699, 0.468845],
    [0.481622, 0.479573, 0.469767],
    [0.485141, 0.482451, 0.470384],
    // 128
    [0.488697, 0.485318, 0.471008],
    [0.492278, 0.488198, 0.471453],
    [0.495913, 0.491076, 0.471751],
    [0.499552, 0.493960, 0.472032],
    [0.503185, 0.496851, 0.472305],
    [0.506866, 0.499743, 0.472432],
    [0.510540, 0.502643, 0.472550],
    [0.514226, 0.505546, 0.472640],
    [0.517920, 0.508454, 0.472707],
    [0.521643, 0.511367, 0.472639],
    [0.525348, 0.514285, 0.472660],
    [0.529086, 0.517207, 0.472543],
    [0.532829, 0.520135, 0.472401],
    [0.536553, 0.523067, 0.472352],
    [0.540307, 0.526005, 0.472163],
    [0.544069, 0.528948, 0.471947],
    [0.547840, 0.531895, 0.471704],
    [0.551612, 0.534849, 0.471439],
    [0.555393, 0.537807, 0.471147],
    [0.559181, 0.540771, 0.470829],
    [0.562972, 0.543741, 0.470488],
    [0.566802, 0.546715, 0.469988],
    [0.570607, 0.549695, 0.469593],
    [0.574417, 0.552682, 0.469172],
    [0.578236, 0.555673, 0.468724],
    [0.582087, 0.558670, 0.468118],
    [0.585916, 0.561674, 0.467618],
    [0.589753, 0.564682, 0.467090],
    [0.593622, 0.567697, 0.466401],
    [0.597469, 0.570718, 0.465821],
    [0.601354, 0.573743, 0.465074],
    [0.605211, 0.576777, 0.464441],
    // 160
    [0.609105, 0.579816, 0.463638],
    [0.612977, 0.582861, 0.462950],
    [0.616852, 0.585913, 0.462237],
    [0.620765, 0.588970, 0.461351],
    [0.624654, 0.592034, 0.460583],
    [0.628576, 0.595104, 0.459641],
    [0.632506, 0.598180, 0.458668],
    [0.636412, 0.601264, 0.457818],
    [0.640352, 0.604354, 0.456791],
    [0.644270, 0.607450, 0.455886],
    [0.648222, 0.610553, 0.454801],
    [0.652178, 0.613664, 0.453689],
    [0.656114, 0.616780, 0.452702],
    [0.660082, 0.619904, 0.451534],
    [0.664055, 0.623034, 0.450338],
    [0.668008, 0.626171, 0.449270],
    [0.671991, 0.629316, 0.448018],
    [0.675981, 0.632468, 0.446736],
    [0.679979, 0.635626, 0.445424],
    [0.683950, 0.638793, 0.444251],
    [0.687957, 0.641966, 0.442886],
    [0.691971, 0.645145, 0.441491],
    [0.695985, 0.648334, 0.440072],
    [0.700008, 0.651529, 0.438624],
    [0.704037, 0.654731, 0.437147],
    [0.708067, 0.657942, 0.435647],
    [0.712105, 0.661160, 0.434117],
    [0.716177, 0.664384, 0.432386],
    [0.720222, 0.667618, 0.430805],
    [0.724274, 0.670859, 0.429194],
    [0.728334, 0.674107, 0.427554],
    [0.732422, 0.677364, 0.425717],
    // 192
    [0.736488, 0.680629, 0.424028],
    [0.740589, 0.683900, 0.422131],
    [0.744664, 0.687181, 0.420393],
    [0.748772, 0.690470, 0.418448],
    [0.752886, 0.693766, 0.416472],
    [0.756975, 0.697071, 0.414659],
    [0.761096, 0.700384, 0.412638],
    [0.765223, 0.703705, 0.410587],
    [0.769353, 0.707035, 0.408516],
    [0.773486, 0.710373, 0.406422],
    [0.777651, 0.713719, 0.404112],
    [0.781795, 0.717074, 0.401966],
    [0.785965, 0.720438, 0.399613],
    [0.790116, 0.723810, 0.397423],
    [0.794298, 0.727190, 0.395016],
    [0.798480, 0.730580, 0.392597],
    [0.802667, 0.733978, 0.390153],
    [0.806859, 0.737385, 0.387684],
    [0.811054, 0.740801, 0.385198],
    [0.815274, 0.744226, 0.382504],
    [0.819499, 0.747659, 0.379785],
    [0.823729, 0.751101, 0.377043],
    [0.827959, 0.754553, 0.374292],
    [0.832192, 0.758014, 0.371529],
    [0.836429, 0.761483, 0.368747],
    [0.840693, 0.764962, 0.365746],
    [0.844957, 0.768450, 0.362741],
    [0.849223, 0.771947, 0.359729],
    [0.853515, 0.775454, 0.356500],
    [0.857809, 0.778969, 0.353259],
    [0.862105, 0.782494, 0.350011],
    [0.866421, 0.786028, 0.346571],
    // 224
    [0.870717, 0.789572, 0.343333],
    [0.875057, 0.793125, 0.339685],
    [0.879378, 0.796687, 0.336241],
    [0.883720, 0.800258, 0.332599],
    [0.888081, 0.803839, 0.328770],
    [0.892440, 0.807430, 0.324968],
    [0.896818, 0.811030, 0.320982],
    [0.901195, 0.814639, 0.317021],
    [0.905589, 0.818257, 0.312889],
    [0.910000, 0.821885, 0.308594],
    [0.914407, 0.825522, 0.304348],
    [0.918828, 0.829168, 0.299960],
    [0.923279, 0.832822, 0.295244],
    [0.927724, 0.836486, 0.290611],
    [0.932180, 0.840159, 0.285880],
    [0.936660, 0.843841, 0.280876],
    [0.941147, 0.847530, 0.275815],
    [0.945654, 0.851228, 0.270532],
    [0.950178, 0.854933, 0.265085],
    [0.954725, 0.858646, 0.259365],
    [0.959284, 0.862365, 0.253563],
    [0.963872, 0.866089, 0.247445],
    [0.968469, 0.869819, 0.241310],
    [0.973114, 0.873550, 0.234677],
    [0.977780, 0.877281, 0.227954],
    [0.982497, 0.881008, 0.220878],
    [0.987293, 0.884718, 0.213336],
    [0.992218, 0.888385, 0.205468],
    [0.994847, 0.892954, 0.203445],
    [0.995249, 0.898384, 0.207561],
    [0.995503, 0.903866, 0.212370],
    [0.995737, 0.909344, 0.217772],
];

// The two tables above were written by a script, not typed: it reads the
// text of `_viridis_data` / `_cividis_data` from the installed
// matplotlib/_cm_listed.py (matplotlib 3.11.2, numpy 2.4.6), checks that
// the tokens parse to `matplotlib.colormaps[name].colors`, and prints each
// row's three tokens unchanged as `[r, g, b],` (with a `// i` comment every
// 32 rows). The hash constants in the tests came from the same run.

#[cfg(test)]
mod tests {
    use super::*;

    /// `0xRRGGBB` as `[r, g, b]`.
    fn hex(c: u32) -> [u8; 3] {
        [(c >> 16) as u8, (c >> 8) as u8, c as u8]
    }

    /// CIE 1976 lightness L* (0 black .. 100 white, D65 white) of an sRGB
    /// colour with components in `[0, 1]`: IEC 61966-2-1 decoding, Rec. 709
    /// luminance, then the CIE L* curve.
    fn lstar(rgb: [f64; 3]) -> f64 {
        let lin = |c: f64| {
            if c <= 0.04045 {
                c / 12.92
            } else {
                ((c + 0.055) / 1.055).powf(2.4)
            }
        };
        let y = 0.2126 * lin(rgb[0]) + 0.7152 * lin(rgb[1]) + 0.0722 * lin(rgb[2]);
        let d = 6.0 / 29.0;
        let f = if y > d * d * d {
            y.cbrt()
        } else {
            y / (3.0 * d * d) + 4.0 / 29.0
        };
        116.0 * f - 16.0
    }

    fn lstar_u8(c: [u8; 3]) -> f64 {
        lstar([
            c[0] as f64 / 255.0,
            c[1] as f64 / 255.0,
            c[2] as f64 / 255.0,
        ])
    }

    /// FNV-1a, 64 bit, over bytes.
    fn fnv1a(bytes: impl IntoIterator<Item = u8>) -> u64 {
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        for b in bytes {
            h ^= b as u64;
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
        h
    }

    /// FNV-1a of the little-endian bits of every `f64`, row-major.
    fn hash_f64(t: &[[f64; 3]; 256]) -> u64 {
        fnv1a(t.iter().flatten().flat_map(|v| v.to_bits().to_le_bytes()))
    }

    fn hash_u8(t: &[[u8; 3]; 256]) -> u64 {
        fnv1a(t.iter().flatten().copied())
    }

    #[test]
    fn lstar_reference_points() {
        assert!((lstar([1.0, 1.0, 1.0]) - 100.0).abs() < 1e-9);
        assert!(lstar([0.0, 0.0, 0.0]).abs() < 1e-12);
        // sRGB #777777 is the standard "L* = 50" grey (50.03).
        assert!((lstar_u8(hex(0x777777)) - 50.03).abs() < 0.02);
        // Pure green is much lighter than pure blue (87.7 vs 32.3).
        assert!((lstar_u8(hex(0x00ff00)) - 87.74).abs() < 0.02);
        assert!((lstar_u8(hex(0x0000ff)) - 32.30).abs() < 0.02);
    }

    #[test]
    fn viridis_and_cividis_ends_and_middle_match_matplotlib() {
        // Printed by matplotlib 3.11.2:
        // `(cm.viridis(i/255, bytes=False)*255).round()` for i = 0, 128, 255,
        // and likewise `cm.cividis`.
        let v = Colormap::Viridis.table();
        assert_eq!(v[0], hex(0x440154));
        assert_eq!(v[128], hex(0x21918c));
        assert_eq!(v[255], hex(0xfde725));
        let c = Colormap::Cividis.table();
        assert_eq!(c[0], hex(0x00224e));
        assert_eq!(c[128], hex(0x7d7c78));
        assert_eq!(c[255], hex(0xfee838));
        // The lookup path gives the same entries.
        assert_eq!(Colormap::Viridis.lookup(128.0 / 255.0), Some(hex(0x21918c)));
        assert_eq!(Colormap::Cividis.lookup(1.0), Some(hex(0xfee838)));
    }

    #[test]
    fn published_data_is_copied_exactly() {
        // Spot values as printed in _cm_listed.py.
        assert_eq!(Colormap::Viridis.data()[0], [0.267004, 0.004874, 0.329415]);
        assert_eq!(
            Colormap::Viridis.data()[255],
            [0.993248, 0.906157, 0.143936]
        );
        assert_eq!(Colormap::Cividis.data()[0], [0.0, 0.135112, 0.304751]);
        assert_eq!(
            Colormap::Cividis.data()[255],
            [0.995737, 0.909344, 0.217772]
        );
        // FNV-1a 64 of the f64 bits of matplotlib 3.11.2's
        // `colormaps[name].colors` (viridis, cividis) and of
        // `LinearSegmentedColormap.from_list('rdbu', _RdBu_data[::-1],
        // N=256)(np.arange(256))[:, :3]`: every entry, every bit.
        assert_eq!(hash_f64(Colormap::Viridis.data()), 0x2494a4d5039909e5);
        assert_eq!(hash_f64(Colormap::Cividis.data()), 0x56d48b533056a8ee);
        assert_eq!(hash_f64(Colormap::Diverging.data()), 0xf5cde60fab4754cd);
        // matplotlib's registered `RdBu` (`from_list("RdBu", _RdBu_data, N=256)`),
        // hashed from numpy running `_create_lookup_table`'s operations (the same
        // script gives the hashes above for `rdbu_r`).
        assert_eq!(
            hash_f64(Colormap::DivergingRedLow.data()),
            0x317d2b2774f663a9
        );
    }

    #[test]
    fn u8_tables_round_to_nearest() {
        // FNV-1a 64 of matplotlib 3.11.2's
        // `(cmap(np.arange(256)/255)[:, :3]*255).round()` as bytes.
        assert_eq!(hash_u8(Colormap::Viridis.table()), 0x1b8e5490518c939b);
        assert_eq!(hash_u8(Colormap::Cividis.table()), 0x7a7f3ae563911aa6);
        assert_eq!(hash_u8(Colormap::Diverging.table()), 0x498dbdaf54954393);
        assert_eq!(
            hash_u8(Colormap::DivergingRedLow.table()),
            0x74d1d10c5c6a4bcb
        );
        // Each 8-bit value is the nearest code to the float, within half a
        // code value (and never a truncation that loses more).
        for cm in Colormap::ALL {
            for (f, b) in cm.data().iter().zip(cm.table()) {
                for c in 0..3 {
                    assert!(
                        (f[c] * 255.0 - b[c] as f64).abs() <= 0.5,
                        "{cm:?} {f:?} {b:?}"
                    );
                }
            }
        }
        // Viridis entry 128 is [0.127568, 0.566949, 0.550556]: *255 =
        // [32.53, 144.57, 140.39]. Rounded: 33, 145, 140; matplotlib's
        // `bytes=True` truncates to [32, 144, 140].
        assert_eq!(Colormap::Viridis.table()[128], [33, 145, 140]);
        assert_ne!(Colormap::Viridis.table()[128], [32, 144, 140]);
        assert_eq!(unit_to_u8(0.0), 0);
        assert_eq!(unit_to_u8(1.0), 255);
        assert_eq!(unit_to_u8(0.5), 128); // 127.5: the half goes up
        assert_eq!(unit_to_u8(-0.1), 0);
        assert_eq!(unit_to_u8(1.1), 255);
        assert_eq!(unit_to_u8(f64::NAN), 0);
    }

    #[test]
    fn sequential_maps_rise_monotonically_in_lightness() {
        for cm in [Colormap::Viridis, Colormap::Cividis] {
            // The published floats: L* strictly increases at every step
            // (smallest step: viridis 0.28, cividis 0.20).
            let lf: Vec<f64> = cm.data().iter().map(|&c| lstar(c)).collect();
            for i in 1..256 {
                assert!(
                    lf[i] > lf[i - 1],
                    "{cm:?} data L* falls at {i}: {} -> {}",
                    lf[i - 1],
                    lf[i]
                );
            }
            // The 8-bit table: rounding to 8 bits can make a step dip
            // (smallest: viridis -0.032 at 94->95, cividis -0.011 at
            // 24->25), so each step may fall by at most 0.5 L*; every two
            // steps strictly rise.
            let lu: Vec<f64> = cm.table().iter().map(|&c| lstar_u8(c)).collect();
            for i in 1..256 {
                assert!(
                    lu[i] > lu[i - 1] - 0.5,
                    "{cm:?} table L* falls at {i}: {} -> {}",
                    lu[i - 1],
                    lu[i]
                );
            }
            for i in 2..256 {
                assert!(
                    lu[i] > lu[i - 2],
                    "{cm:?} table L* not rising over {}..={i}",
                    i - 2
                );
            }
            assert!(
                lu[0] < 20.0 && lu[255] > 85.0,
                "{cm:?} range {} .. {}",
                lu[0],
                lu[255]
            );
        }
    }

    #[test]
    fn diverging_control_colours_land_where_from_list_puts_them() {
        // ColorBrewer RdBu (11 classes), reversed: class k of the reversed
        // list sits at x = k / 10, i.e. entry 25.5 k; the even classes fall
        // on entries 0, 51, 102, 153, 204, 255.
        let t = Colormap::Diverging.table();
        for (i, c) in [
            (0, 0x053061),
            (51, 0x4393c3),
            (102, 0xd1e5f0),
            (153, 0xfddbc7),
            (204, 0xd6604d),
            (255, 0x67001f),
        ] {
            assert_eq!(t[i], hex(c), "entry {i}");
        }
        // Exact f64 values printed by matplotlib 3.11.2 (bits of
        // `from_list('rdbu', _RdBu_data[::-1], N=256)(i)[:3]`):
        // entry 1 = [0.023913879277201077, 0.19653979238754324, 0.3919261822376009],
        // entry 100 = [0.800230680507497, 0.8881968473663976, 0.9356401384083045],
        // entry 200 = [0.8576701268742791, 0.4189158016147636, 0.33456362937331796].
        let bits = |i: usize| Colormap::Diverging.data()[i].map(f64::to_bits);
        assert_eq!(
            bits(1),
            [0x3f987ce145aa0e73, 0x3fc9283746556473, 0x3fd915518dca0642]
        );
        assert_eq!(
            bits(100),
            [0x3fe99b7d5f412304, 0x3fec6c1bcb7b2adb, 0x3fedf0c396693c0f]
        );
        assert_eq!(
            bits(200),
            [0x3feb72089f35cc63, 0x3fdacf8438eda258, 0x3fd5697d91a5b9ce]
        );
    }

    /// matplotlib's `RdBu` is `RdBu_r` read backwards: their 8-bit tables are each
    /// other's reverse, and their floats agree to within rounding (the two are
    /// interpolated from either end).
    #[test]
    fn rdbu_is_rdbu_r_reversed() {
        let (f, r) = (Colormap::DivergingRedLow, Colormap::Diverging);
        for i in 0..256 {
            assert_eq!(f.table()[i], r.table()[255 - i], "entry {i}");
            for c in 0..3 {
                let d = (f.data()[i][c] - r.data()[255 - i][c]).abs();
                assert!(d <= 1e-15, "entry {i} channel {c}: {d:e}");
            }
        }
        assert_eq!(f.table()[0], hex(0x67001f));
        assert_eq!(f.table()[255], hex(0x053061));
    }

    #[test]
    fn diverging_is_blue_white_red_and_nearly_symmetric_in_lightness() {
        let cm = Colormap::Diverging;
        let t = cm.table();
        let [r, g, b] = t[0];
        assert!(b > r && b > g, "entry 0 is not blue-dominant: {:?}", t[0]);
        let [r, g, b] = t[255];
        assert!(
            r > g && r > b,
            "entry 255 is not red-dominant: {:?}",
            t[255]
        );
        for i in [127, 128] {
            let c = t[i];
            assert!(
                c.iter().all(|&v| v >= 240),
                "entry {i} not near-white: {c:?}"
            );
            assert!(
                c.iter().max().unwrap() - c.iter().min().unwrap() <= 2,
                "entry {i} tinted: {c:?}"
            );
            assert!(lstar_u8(c) > 96.0);
        }
        // Lightness rises to the white middle and falls after it.
        let lu: Vec<f64> = t.iter().map(|&c| lstar_u8(c)).collect();
        let lf: Vec<f64> = cm.data().iter().map(|&c| lstar(c)).collect();
        for l in [&lu, &lf] {
            for i in 1..128 {
                assert!(l[i] > l[i - 1], "L* not rising at {i}");
            }
            for i in 129..256 {
                assert!(l[i] < l[i - 1], "L* not falling at {i}");
            }
        }
        // Symmetry about the middle: entry i against entry 255 - i. The two
        // arms of ColorBrewer's RdBu are not exactly matched: the red arm is
        // darker at classes 1-3 (#b2182b L* 38.4 vs #2166ac L* 42.5), so the
        // largest mismatch is 4.4 L* (floats; 4.6 for the 8-bit table,
        // at entries 33-35 against 222-220). Within 2 L* holds at the ends and in the
        // middle fifth, not over the whole map.
        for l in [&lu, &lf] {
            for i in 0..128 {
                let d = (l[i] - l[255 - i]).abs();
                assert!(d < 5.0, "L* asymmetry {d} at {i}");
                if !(4..104).contains(&i) {
                    assert!(d < 2.0, "L* asymmetry {d} at {i}");
                }
            }
        }
    }

    #[test]
    fn index_edge_cases() {
        assert_eq!(Colormap::index(0.0), Some(0));
        assert_eq!(Colormap::index(1.0), Some(255));
        assert_eq!(Colormap::index(0.999), Some(255));
        assert_eq!(Colormap::index(-0.25), Some(0));
        assert_eq!(Colormap::index(-1e-300), Some(0));
        assert_eq!(Colormap::index(1.5), Some(255));
        assert_eq!(Colormap::index(f64::NEG_INFINITY), Some(0));
        assert_eq!(Colormap::index(f64::INFINITY), Some(255));
        assert_eq!(Colormap::index(f64::NAN), None);
        assert_eq!(Colormap::index(0.5), Some(128));
        assert_eq!(Colormap::index(1.0 / 256.0), Some(1));
        assert_eq!(Colormap::index(0.9999 / 256.0), Some(0));
        assert_eq!(Colormap::index(255.0 / 256.0), Some(255));
        assert_eq!(Colormap::index(254.99 / 256.0), Some(254));
        // matplotlib's convention for N = 256: t = i / 255 is entry i.
        for i in 0..256 {
            assert_eq!(Colormap::index(i as f64 / 255.0), Some(i));
        }
        for cm in Colormap::ALL {
            assert_eq!(cm.lookup(f64::NAN), None);
            assert_eq!(cm.lookup(0.0), Some(cm.table()[0]));
            assert_eq!(cm.lookup(2.0), Some(cm.table()[255]));
        }
    }

    #[test]
    fn names_round_trip() {
        for cm in Colormap::ALL {
            assert_eq!(Colormap::from_name(cm.name()), Some(cm));
            assert_eq!(Colormap::from_name(&cm.name().to_uppercase()), Some(cm));
            assert!(Colormap::names().contains(cm.name()));
        }
        assert_eq!(Colormap::from_name("Diverging"), Some(Colormap::Diverging));
        // matplotlib's names: `RdBu` is red below, `RdBu_r` blue below.
        assert_eq!(Colormap::from_name("RdBu_r"), Some(Colormap::Diverging));
        assert_eq!(Colormap::from_name("RdBu"), Some(Colormap::DivergingRedLow));
        assert_eq!(Colormap::from_name("Viridis"), Some(Colormap::Viridis));
        assert_eq!(Colormap::from_name("jet"), None);
        assert_eq!(Colormap::from_name(""), None);
        assert_eq!(Colormap::from_name("viridis_r"), None);
        assert_eq!(
            Colormap::names(),
            "viridis, cividis, rdbu_r (diverging), rdbu"
        );
        let names: Vec<&str> = Colormap::ALL.iter().map(|c| c.name()).collect();
        assert_eq!(names, ["viridis", "cividis", "rdbu_r", "rdbu"]);
        assert_eq!(Colormap::default(), Colormap::Viridis);
        let div: Vec<bool> = Colormap::ALL.iter().map(|c| c.is_diverging()).collect();
        assert_eq!(div, [false, false, true, true]);
    }
}
