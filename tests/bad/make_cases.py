#!/usr/bin/env python3
# Regenerates the malformed-scene corpus of tests/bad: every NAME.sff (and the data files some
# cases use) and cases.tsv. A " <<" in a scene line marks the line the error must name; it is
# removed from the file and its line number goes into the expected message.
# Usage: python3 make_cases.py [OUTPUT_DIR]   (default: the directory of this script)
import os, sys
OUT = sys.argv[1] if len(sys.argv) > 1 else os.path.dirname(os.path.abspath(__file__))

LIGHT = "1 0 10 10 1 1 1 - point light"
SURF = "1 0.5 0.5 0.5 0.5 0.5 0.5 0.2 0.2 0.2 20 0 0 0 0 - grey"
SPHERE = "1 1 1 0 0 0 1 - sphere"
IDENT = "1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1"

def scene(eye="0 0 10", look="0 0 0", up="0 1 0", angles="30 30", bg="0.1 0.1 0.1",
          amb="0.1 0.1 0.1", lights=(LIGHT,), surfaces=(SURF,), objects=(SPHERE,), tail=None,
          cut=None):
    lines = ["View", eye + " - eye", look + " - look", up + " - up", angles + " - angles",
             "Colors", bg + " - background", amb + " - ambient", "Lights"]
    lines += list(lights) + ["", "Surfaces"] + list(surfaces) + ["", "Objects"] + list(objects)
    if tail is not None:
        lines += tail
    text = "\n".join(lines) + "\n"
    return text

cases = []   # (name, options, expect-with-{L}, text, explicit line or None)
def case(name, expect, text, options="w64 h64", line=None, extra=None):
    cases.append((name, options, expect, text, line, extra))

M = " <<"  # marks the line the error must name

# --- numbers -----------------------------------------------------------------------------
case("bad_number", "bad EYE POINT Y: expected a number, found 'abc'", scene(eye="0 abc 10" + M))
case("bad_number_radius", "bad OBJECT (SPHERE) Radius: expected a number, found 'r1'",
     scene(objects=["1 1 1 0 0 0 r1 - sphere" + M]))
case("nan_value", "bad LOOK POINT X: 'nan' is not a finite number", scene(look="nan 0 0" + M))
case("inf_value", "bad LIGHT BRIGHTNESS Green: 'inf' is not a finite number",
     scene(lights=["1 0 10 10 1 inf 1" + M]))
case("overflow_value", "bad OBJECT (SPHERE) CENTER Z: '1e999' is not a finite number",
     scene(objects=["1 1 1 0 0 1e999 1" + M]))
case("coordinate_too_big", "EYE POINT X 200000 is above 100000", scene(eye="200000 0 10" + M))
# --- view ----------------------------------------------------------------------------------
case("view_angle_high", "HORIZONTAL VIEW Angle 95 is above 89.5", scene(angles="95 30" + M))
case("view_angle_low", "VERTICAL VIEW Angle 0.2 is below 0.5", scene(angles="30 0.2" + M))
case("eye_equals_look", "EYE POINT equal to LOOK POINT", scene(eye="1 2 3" + M, look="1 2 3"))
case("up_parallel", "bad UP VECTOR", scene(up="0 0 2" + M))
case("up_zero", "no UP VECTOR", scene(up="0 0 0" + M))
# --- colours -------------------------------------------------------------------------------
case("background_range", "BACK COLOR Red 1.5 is above 1", scene(bg="1.5 0 0" + M))
case("ambient_negative", "LIGHT AMBIENT Blue -0.1 is below 0", scene(amb="0.1 0.1 -0.1" + M))
# --- lights --------------------------------------------------------------------------------
case("light_id_invalid", "invalid LIGHT ID 5", scene(lights=["5 0 10 10 1 1 1" + M]))
case("light_id_zero", "LIGHT ID 0 is below 1", scene(lights=["0 0 10 10 1 1 1" + M]))
case("light_brightness", "LIGHT BRIGHTNESS Red 301 is above 300",
     scene(lights=[LIGHT, "1 0 10 10 301 1 1" + M]))
case("light_brightness_negative", "LIGHT BRIGHTNESS Blue -300.5 is below -300",
     scene(lights=["1 0 10 10 1 1 -300.5" + M]))
case("spot_angle", "LIGHT ILLUMINATION Angle 200 is above 180",
     scene(lights=["2 0 10 10 1 1 1 0 -1 -1 200 1" + M]))
case("spot_factor", "LIGHT LIGHTING Factor 0.5 is below 1",
     scene(lights=["2 0 10 10 1 1 1 0 -1 -1 30 0.5" + M]))
case("spot_zero_direction", "no LIGHT Vector", scene(lights=["2 0 10 10 1 1 1 0 0 0 30 1" + M]))
case("extended_samples", "LIGHT Samples 300 is above 256",
     scene(lights=["3 0 10 10 1 1 1 1 300" + M]))
case("extended_radius", "LIGHT Radius -1 is below 0",
     scene(lights=["3 0 10 10 1 1 1 -1 4" + M]))
case("planar_zero_vector", "no LIGHT1 Vector",
     scene(lights=["4 0 10 10 1 1 1 0 0 0 0 1 0 4 4" + M]))
case("planar_samples2", "LIGHT VECTOR2 Samples 257 is above 256",
     scene(lights=["4 0 10 10 1 1 1 1 0 0 0 1 0 4 257" + M]))
# --- surfaces ------------------------------------------------------------------------------
case("surface_id_invalid", "invalid SURFACE ID 3",
     scene(surfaces=["3 0.5 0.5 0.5 0.5 0.5 0.5 0.2 0.2 0.2 20 0 0 0 0" + M]))
case("surface_color", "SURFACE COLOR Red 1.2 is above 1",
     scene(surfaces=[SURF, "1 1.2 0.5 0.5 0.5 0.5 0.5 0.2 0.2 0.2 20 0 0 0 0" + M]))
case("surface_color_blue", "SURFACE COLOR Blue -0.5 is below 0",
     scene(surfaces=["1 0.5 0.5 -0.5 0.5 0.5 0.5 0.2 0.2 0.2 20 0 0 0 0" + M]))
case("surface_diffusion", "SURFACE DIFFUSION Green 1.01 is above 1",
     scene(surfaces=["1 0.5 0.5 0.5 0.5 1.01 0.5 0.2 0.2 0.2 20 0 0 0 0" + M]))
case("phong_301", "SURFACE SPECULARITY PHONG factor 301 is above 300",
     scene(surfaces=["1 0.5 0.5 0.5 0.5 0.5 0.5 0.2 0.2 0.2 301 0 0 0 0" + M]))
case("strauss_smoothness", "SURFACE SMOOTHNESS Green 2 is above 1",
     scene(surfaces=["2 0.5 0.5 0.5 0.5 2 0.5 0 0 0 0 0 0" + M]))
# --- objects -------------------------------------------------------------------------------
case("object_id_invalid", "invalid OBJECT ID 8", scene(objects=[SPHERE, "8 1 1 0 0 0 1" + M]))
case("object_id_above_67", "invalid OBJECT ID 68", scene(objects=["68 1 1 0 0 0 1" + M]))
case("object_id_zero", "OBJECT ID 0 is below 1", scene(objects=["0 1 1 0 0 0 1" + M]))
case("surface_index_high", "OBJECT (SPHERE) SURFACE ID 2 is above 1",
     scene(objects=[SPHERE, "1 2 1 0 0 0 1" + M]))
case("surface_index_zero", "OBJECT (BOX) SURFACE ID 0 is below 1",
     scene(objects=["2 0 1 0 0 0 1 1 1" + M]))
case("refraction_low", "OBJECT (SPHERE) REFRACTION factor 0.5 is below 1",
     scene(objects=["1 1 0.5 0 0 0 1" + M]))
case("refraction_high", "OBJECT (BOX) REFRACTION factor 301 is above 300",
     scene(objects=["2 1 301 0 0 0 1 1 1" + M]))
case("sphere_radius_zero", "OBJECT (SPHERE) Radius 0 is below 1e-12",
     scene(objects=["1 1 1 0 0 0 0" + M]))
case("box_size", "OBJECT (BOX) SIZE Y -1 is below 1e-12",
     scene(objects=["2 1 1 0 0 0 1 -1 1" + M]))
case("cone_apex_radius", "bad OBJECT (CONE) APEX Radius: 2 is larger than the base radius 1",
     scene(objects=["4 1 1 0 0 0 1 0 2 0 2" + M]))
case("cone_apex_equals_base", "bad OBJECT (CONE) APEX and BASE",
     scene(objects=["4 1 1 0 1 0 1 0 1 0 0.5" + M]))
case("cone_base_radius_zero", "OBJECT (CONE) BASE Radius 0 is below 1e-12",
     scene(objects=["4 1 1 0 0 0 0 0 2 0 0" + M]))
# --- polygons, triangles --------------------------------------------------------------------
POLY = "5 1 1 0 0 0 1 1 1 - polygon"
SQ = ["0 0 0", "1 0 0", "1 1 0", "0 1 0"]
case("polygon_too_many_vertices", "too many OBJECT (POLYGON) VERTEX Coordinates",
     scene(objects=[POLY, "3 1 2 3", "", "0 0 0", "1 0 0", "0 1 0", "1 1 0" + M, "", SPHERE]))
# An index beyond the vertex lines is said at the index's line.
case("polygon_not_enough_vertices",
     "OBJECT (POLYGON) VERTEX ID 4 is beyond the block's 3 VERTEX Coordinates",
     scene(objects=[POLY, "4 1 2 3 4" + M, "", "0 0 0", "1 0 0", "1 1 0", "", SPHERE]))
# With sfftrace's own options a polygon's indices stay on its line (rtrace reads on).
case("polygon_count_past_line",
     "OBJECT (POLYGON) VERTICES Polygon 4, but its line holds 3 VERTEX IDs",
     scene(objects=[POLY, "4 1 2 3" + M, "3 1 2 3", "", "0 0 0", "1 0 0", "1 1 0", "", SPHERE]),
     options="--size 64x64")
case("polygon_two_vertices", "OBJECT (POLYGON) VERTICES Polygon 2 is below 3",
     scene(objects=[POLY, "2 1 2" + M, "", "0 0 0", "1 0 0", "", SPHERE]))
case("polygon_vertex_index_zero", "OBJECT (POLYGON) VERTEX ID 0 is below 1",
     scene(objects=[POLY, "3 0 1 2" + M, "", "0 0 0", "1 0 0", "1 1 0", "", SPHERE]))
case("polygon_vertex_index_huge",
     "OBJECT (POLYGON) VERTEX ID 2000000000 is beyond the block's 4 VERTEX Coordinates",
     scene(objects=[POLY, "4 1 2 3 2000000000" + M, ""] + SQ + ["", SPHERE]))
# "5 1000000000": a count of 10^9 with a 4-index line. Indices wrap over lines (sff.md 7),
# so the reader goes on into the vertex lines and stops at the first 0 coordinate.
case("polygon_huge_count", "OBJECT (POLYGON) VERTEX ID 0 is below 1",
     scene(objects=["5 1 1 0 0 0 1 1 1 -", "1000000000 1 2 3 4", "", "0 0 0" + M, "1 0 0",
                    "1 1 0", "0 1 0", "", SPHERE]))
# The file ends on the index line; end-of-file errors name the file's last line.
case("polygon_huge_count_eof", "unexpected end of file: expected OBJECT (POLYGON) VERTEX ID",
     scene(objects=["5 1 1 0 0 0 1 1 1 -", "1000000000 1 2 3 4"]), line=17)
case("polygon_no_polygons", "no polygons in the POLYGON block",
     scene(objects=[POLY, "" + M, "0 0 0", "", SPHERE]))
case("polygon_negative_scale", "OBJECT (POLYGON) SCALE Y -1 is below 0",
     scene(objects=["5 1 1 0 0 0 1 -1 1 -" + M, "3 1 2 3", "", "0 0 0", "1 0 0", "0 1 0"]))
case("polygon_missing_file", "unable to open POLYGON (no_such_polygon.dat)",
     scene(objects=[SPHERE, "5 1 1 0 0 0 1 1 1 no_such_polygon.dat" + M]))
case("triangle_missing_file", "unable to open TRIANGLE (no_such_triangles.dat)",
     scene(objects=["6 1 1 0 0 0 1 1 1 no_such_triangles.dat" + M]))
case("triangle_zero_normal", "no OBJECT (TRIANGLE) VERTEX Normal: vertex 2 has a zero normal",
     scene(objects=["6 1 1 0 0 0 1 1 1 - triangle",
                    "0 0 0 0 0 1  1 0 0 0 0 0  0 1 0 0 0 1" + M, "", SPHERE]))
case("triangle_vertex_surface_high", "OBJECT (TRIANGLE) VERTEX 3 SURFACE ID 2 is above 1",
     scene(objects=["6 0 1 0 0 0 1 1 1 - triangle",
                    "0 0 0 0 0 1  1 0 0 0 0 1  0 1 0 0 0 1  1 1 2" + M, "", SPHERE]))
# --- transformations, inline textures --------------------------------------------------------
case("transform_before_object", "no OBJECTS before TRANSFORMATION",
     scene(objects=["65 0 " + IDENT + M, SPHERE]))
case("transform_singular", "TRANSFORMATION Matrix not invertible",
     scene(objects=[SPHERE, "65 0 1 0 0 0 0 1 0 0 0 0 0 0 0 0 0 1" + M]))
case("transform_objref_high", "TRANSFORMATION OBJECT ID 3 is above 1",
     scene(objects=[SPHERE, "65 3 " + IDENT + M]))
case("texture_inline_before_object", "no OBJECTS before TEXTURE",
     scene(objects=["64 0 0 " + IDENT + M, SPHERE]), options="w64 h64 t1")
# --- CSG and lists -------------------------------------------------------------------------
case("csg_next_outside", "CSG next (66 1) outside a CSG tree", scene(objects=[SPHERE, "66 1" + M]))
case("csg_end_outside", "CSG end (66 2) outside a CSG tree", scene(objects=[SPHERE, "66 2" + M]))
case("csg_incomplete", "incomplete CSG OBJECT(S)",
     scene(objects=[SPHERE, "66 0 0 0 1" + M, SPHERE, "66 1", "1 1 1 0.5 0 0 1"]))
case("csg_empty_left", "invalid CSG NODE (empty left subtree)",
     scene(objects=["66 0 0 0 0", "66 1" + M, SPHERE, "66 2"]))
case("csg_empty_right", "invalid CSG NODE (empty right subtree)",
     scene(objects=["66 0 0 0 1", SPHERE, "66 1", "66 2" + M]))
case("csg_no_right", "invalid CSG NODE (no right subtree)",
     scene(objects=["66 0 0 0 2", SPHERE, "66 2" + M]))
case("csg_two_nexts", "invalid CSG NODE (already has right subtree)",
     scene(objects=["66 0 0 0 0", SPHERE, "66 1", SPHERE, "66 1" + M, SPHERE, "66 2"]))
case("csg_operation", "OBJECT (CSG) OPERATION 3 is above 2",
     scene(objects=["66 0 0 0 3" + M, SPHERE, "66 1", SPHERE, "66 2"]))
case("list_one_member", "invalid LIST (must have at least 2 OBJECTS)",
     scene(objects=["67 0 0 0", SPHERE, "67 1" + M]))
case("list_nested", "too many LIST LEVELS",
     scene(objects=["67 0 0 0", SPHERE, "67 0 0 0" + M, SPHERE, SPHERE, "67 1", "67 1"]))
case("list_end_outside", "no LIST: list end (67 1) outside a list",
     scene(objects=[SPHERE, "67 1" + M]))
case("list_incomplete", "incomplete LIST of OBJECT(S)",
     scene(objects=["67 0 0 0" + M, SPHERE, "1 1 1 2 0 0 1"]))
# --- truncation and missing sections --------------------------------------------------------
def lines_of(text, n):
    return "\n".join(text.split("\n")[:n]) + "\n"
full = scene()
case("truncated_view", "unexpected end of file: expected LOOK POINT X", lines_of(full, 2), line=2)
case("truncated_mid_light", "unexpected end of file: expected LIGHT BRIGHTNESS Red",
     "\n".join(full.split("\n")[:9]) + "\n1 0 10 10\n", line=10)
case("truncated_before_surfaces", "the file ends before its Surfaces section", lines_of(full, 11),
     line=10)
case("truncated_before_objects", "the file ends before its Objects section", lines_of(full, 14),
     line=13)
case("truncated_mid_record", "unexpected end of file: expected OBJECT (SPHERE) CENTER Z",
     lines_of(full, 15) + "1 1 1 0 0\n", line=16)
case("truncated_mid_polygon", "OBJECT (POLYGON) VERTEX ID 4 is beyond the block's 2 VERTEX Coordinates",
     lines_of(full, 15) + POLY + "\n4 1 2 3 4\n\n0 0 0\n1 0 0\n", line=17)
case("no_surfaces", "no SURFACES", scene(surfaces=[]), line=13)
case("no_objects", "no OBJECTS", scene(objects=[], tail=["", "End"]), line=16)
case("no_objects_eof", "no OBJECTS", lines_of(full, 15), line=16)
# --- Textures section (t2) -----------------------------------------------------------------
TEX = ["", "Textures"]
case("textures_absent_t2", "t2 asks for a Textures section, but the file ends here", scene(),
     options="w64 h64 t2", line=17)
case("texture_objref_high", "TEXTURE OBJECT ID 5 is above 1",
     scene(tail=TEX + ["0 5 " + IDENT + M]), options="w64 h64 t2")
case("texture_objref_zero", "TEXTURE OBJECT ID 0 is below 1",
     scene(tail=TEX + ["0 0 " + IDENT + M]), options="w64 h64 t2")
case("texture_singular", "TEXTURE Matrix not invertible",
     scene(tail=TEX + ["0 1 1 0 0 0 0 1 0 0 0 0 0 0 0 0 0 1" + M]), options="w64 h64 t2")
case("texture_id_high", "TEXTURE ID 21 is above 20",
     scene(tail=TEX + ["21 1 " + IDENT + M]), options="w64 h64 t2")
case("texture_surface_high", "CHECKER SURFACE ID 3 is above 1",
     scene(tail=TEX + ["1 1 " + IDENT + " 3" + M]), options="w64 h64 t2")
case("colormap_missing", "unable to open COLOR MAP (no_such_colors.map)",
     scene(tail=TEX + ["4 1 " + IDENT + " no_such_colors.map" + M]), options="w64 h64 t2")
case("imagemap_missing", "unable to open IMAGE (no_such_image.pic)",
     scene(tail=TEX + ["18 1 " + IDENT + " 0 0 1 2 no_such_image.pic" + M]), options="w64 h64 t2")
# --- more lexical cases and external data files ---------------------------------------------
case("empty_file", "unexpected end of file: expected EYE POINT X", "", line=1)
case("crlf_line_numbers", "bad SURFACE COLOR Green: expected a number, found 'x'",
     scene(surfaces=["1 0.5 x 0.5 0.5 0.5 0.5 0.2 0.2 0.2 20 0 0 0 0" + M]).replace("\n", "\r\n"))
case("comment_lines_line_number", "OBJECT (SPHERE) Radius -2 is below 1e-12",
     scene(objects=[SPHERE, "# a comment line", "# another one", "1 1 1 0 0 0 -2" + M]))
case("nul_byte", "a NUL byte: this is binary data, not a scene",
     scene(eye="0 \0 10" + M))
# --- extremes: nesting past the limit, tokens no format allows ---------------------------------
DEEP = 257  # kMaxGroupNesting + 1: the innermost opening is the mistake
case("csg_too_deep", "too many CSG LEVELS: CSG trees and lists nest at most 256 levels deep",
     scene(objects=["66 0 0 0 0"] * (DEEP - 1) + ["66 0 0 0 0" + M, SPHERE] +
           ["66 1", SPHERE, "66 2"] * DEEP))
case("number_huge", "bad OBJECT (SPHERE) Radius: '" + "1" * 40 + "...' is not a finite number",
     scene(objects=["1 1 1 0 0 0 " + "1" * 100000 + M]))
case("name_too_long", "bad OBJECT (POLYGON) file name (or -): '" + "p" * 40 +
     "...' is longer than any name (4096 characters)",
     scene(objects=["5 1 1 0 0 0 1 1 1 " + "p" * 5000 + M]))
case("text_missing_file", "unable to open TEXT (no_such_text.t3d)",
     scene(objects=["7 1 1 no_such_text.t3d" + M]))
case("patch_missing_file", "unable to open PATCH (no_such_patch.dat)",
     scene(objects=["3 1 1 0 0 0 1 1 1 no_such_patch.dat" + M]))
case("polygon_data_short", "OBJECT (POLYGON) VERTEX ID 4 is beyond the block's 3 VERTEX Coordinates",
     scene(objects=["5 1 1 0 0 0 1 1 1 polygon_data_short.dat"]), line=-1,
     extra={"polygon_data_short.dat": ("4 1 2 3 4\n\n0 0 0\n1 0 0\n1 1 0\n", 1)})
case("colormap_short", "COLOR MAP has 3 entries; it needs 256 lines of R G B",
     scene(tail=TEX + ["4 1 " + IDENT + " colormap_short.map"]), options="w64 h64 t2", line=-1,
     extra={"colormap_short.map": ("0 0 0\n128 128 128\n255 255 255\n", 4)})
case("colormap_entry_range", "COLOR MAP Green 256 is above 255",
     scene(tail=TEX + ["4 1 " + IDENT + " colormap_entry_range.map"]), options="w64 h64 t2", line=-1,
     extra={"colormap_entry_range.map": ("0 0 0\n1 256 1\n", 2)})
# --- command line --------------------------------------------------------------------------
case("cli_unknown_option", "unknown option word 'k3'", scene(), options="w64 h64 k3", line=0)
case("cli_width_small", "option w8: 8 must be a whole number from 16 to 65535", scene(),
     options="w8 h64", line=0)

os.makedirs(OUT, exist_ok=True)
rows = []
names = set()
for name, options, expect, text, line, extra in cases:
    assert name not in names, name
    names.add(name)
    if line is None:
        ls = text.split("\n")
        marked = [i for i, l in enumerate(ls) if M in l]
        assert len(marked) == 1, name
        line = marked[0] + 1
        ls[marked[0]] = ls[marked[0]].replace(M, "")
        text = "\n".join(ls)
    assert M not in text, name
    with open(os.path.join(OUT, name + ".sff"), "w") as f:
        f.write(text)
    where = f"{name}.sff:{line}"
    for fname, (content, fline) in (extra or {}).items():
        with open(os.path.join(OUT, fname), "w") as f:
            f.write(content)
        where = f"./{fname}:{fline}"   # errors inside a data file name that file
    full_expect = expect if line == 0 else f"{where}: {expect}"
    assert "\t" not in full_expect
    rows.append(f"{name}\t{options}\t{full_expect}")
with open(os.path.join(OUT, "cases.tsv"), "w") as f:
    f.write("# name\toptions\texpected stderr substring (see run_bad_case.cmake)\n")
    f.write("\n".join(rows) + "\n")
print(len(rows), "cases")
