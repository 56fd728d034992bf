#!/usr/bin/env python3
# Regenerates the malformed-scene corpus of tests/bad: every NAME.sff or NAME.nff (and the data
# files some cases use) and cases.tsv. A " <<" in a scene line marks the line the error must name; it is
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

cases = []   # (name, options, expect, text, explicit line or None, data files, extension)
def case(name, expect, text, options="w64 h64", line=None, extra=None, ext="sff"):
    cases.append((name, options, expect, text, line, extra, ext))

def with_lines(text, changes):
    """`text` with some of its lines (1-based: new text) replaced."""
    lines = text.split("\n")
    for number, replacement in changes.items():
        lines[number - 1] = replacement
    return "\n".join(lines)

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
# so the reader goes on into the vertex lines and stops at the first 0 coordinate; the error
# names the polygon's line.
case("polygon_huge_count", "OBJECT (POLYGON) polygon needs 1000000001 numbers, line 17 has 5; "
     "reading on at line 19: OBJECT (POLYGON) VERTEX ID 0 is below 1",
     scene(objects=["5 1 1 0 0 0 1 1 1 -", "1000000000 1 2 3 4" + M, "", "0 0 0", "1 0 0",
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
# --- records short of numbers on their line -------------------------------------------------
# The reference reads a record's numbers across line ends, so a record that lacks some takes the
# next line's; when it then fails (a word, a value out of range, the end of the file), the error
# names the record's own line and what that line holds, not the line it read on into.
NOT_FOUND = "no such file beside the scene or in the working directory"
case("line_short_view_angles", "VIEW Angles needs 2 numbers, line 5 has 1; reading on at line 6: "
     "bad VERTICAL VIEW Angle: expected a number, found 'Colors'",
     with_lines(scene(), {5: "30" + M}))
case("line_short_ambient", "LIGHT AMBIENT needs 3 numbers, line 8 has 2; reading on at line 9: "
     "bad LIGHT AMBIENT Blue: expected a number, found 'Lights'",
     with_lines(scene(), {8: "0.1 0.1" + M}))
case("line_short_point_light", "LIGHT (point) needs 7 numbers, line 10 has 6; reading on at line "
     "12: bad LIGHT BRIGHTNESS Blue: expected a number, found 'Surfaces'",
     scene(lights=["1 0 10 10 1 1" + M]))
# The spot light's angle and factor come from the next light: 4 and 0.
case("line_short_spot_light", "LIGHT (spot) needs 13 numbers, line 10 has 10; reading on at "
     "line 11: LIGHT LIGHTING Factor 0 is below 1",
     scene(lights=["2 0 10 10 1 1 1 0 -1 -1" + M, "4 0 10 10 1 1 1 1 0 0 0 1 0 4 4"]))
case("line_short_extended_light", "LIGHT (extended) needs 9 numbers, line 10 has 8; reading on "
     "at line 12: bad LIGHT Samples: expected a number, found 'Surfaces'",
     scene(lights=["3 0 10 10 1 1 1 0.5" + M]))
case("line_short_planar_light", "LIGHT (planar) needs 15 numbers, line 10 has 14; reading on at "
     "line 12: bad LIGHT VECTOR2 Samples: expected a number, found 'Surfaces'",
     scene(lights=["4 0 10 10 1 1 1 1 0 0 0 1 0 4" + M]))
# The surface lacks its last 4 numbers and takes the next surface's first ones: a metalness of 2.
case("line_short_surface", "SURFACE type 1 needs 15 numbers, line 13 has 11; reading on at line "
     "14: SURFACE METALNESS factor 2 is above 1",
     scene(surfaces=["1 0.5 0.5 0.5 0.5 0.5 0.5 0.2 0.2 0.2 20" + M,
                     "2 0.5 0.5 0.5 0.5 0.5 0.5 0 0 0 0 0 0"]))
case("line_short_surface_strauss", "SURFACE type 2 needs 13 numbers, line 13 has 10; reading on "
     "at line 15: bad SURFACE TRANSPARENCY Red: expected a number, found 'Objects'",
     scene(surfaces=["2 0.5 0.5 0.5 0.5 0.5 0.5 0 0 0" + M]))
case("line_short_sphere", "OBJECT (SPHERE) needs 7 numbers, line 16 has 6; reading on at line "
     "18: bad OBJECT (SPHERE) Radius: expected a number, found 'End'",
     scene(objects=["1 1 1 0 0 0" + M], tail=["", "End"]))
case("line_short_box", "OBJECT (BOX) needs 9 numbers, line 17 has 8; reading on at line 19: "
     "bad OBJECT (BOX) SIZE Z: expected a number, found 'End'",
     scene(objects=[SPHERE, "2 1 1 0 0 0 1 1" + M], tail=["", "End"]))
# The cone's apex radius is the next cone's ID, 4: larger than its base radius.
case("line_short_cone", "OBJECT (CONE) needs 11 numbers, line 16 has 10; reading on at line 17: "
     "bad OBJECT (CONE) APEX Radius: 4 is larger than the base radius 1",
     scene(objects=["4 1 1 0 0 0 1 0 2 0" + M, "4 1 1 0 2 0 1 0 3 0 0.5"]))
# No "-": the polygon's first index is taken for its data file's name.
case("line_short_polygon_header", "OBJECT (POLYGON) needs 9 numbers and a file name, line 16 has "
     "no file name; reading on at line 17: unable to open POLYGON (4): " + NOT_FOUND,
     scene(objects=["5 1 1 0 0 0 1 1 1" + M, "4 1 2 3 4", ""] + SQ + ["", SPHERE]))
case("line_short_polygon", "OBJECT (POLYGON) polygon needs 5 numbers, line 17 has 4; reading on "
     "at line 19: OBJECT (POLYGON) VERTEX ID 0 is below 1",
     scene(objects=[POLY, "4 1 2 3" + M, ""] + SQ + ["", SPHERE]))
case("line_short_polygon_vertex", "OBJECT (POLYGON) VERTEX needs 3 numbers, line 21 has 2; "
     "reading on at line 23: bad OBJECT (POLYGON) VERTEX Z: expected a number, found 'End'",
     scene(objects=[POLY, "3 1 2 3", "", "0 0 0", "1 0 0", "0 1" + M], tail=["", "End"]))
case("line_short_patch", "OBJECT (PATCH) patch needs 12 numbers, line 17 has 11; reading on at "
     "line 19: OBJECT (PATCH) VERTEX ID 0 is below 1",
     scene(objects=["3 1 1 0 0 0 1 1 1 -", "1 2 3 4 5 6 7 8 9 10 11" + M, ""] +
           [f"{x} {y} 0" for y in range(3) for x in range(4)] + ["", SPHERE]))
case("line_short_triangle", "OBJECT (TRIANGLE) triangle needs 18 numbers, line 17 has 17; "
     "reading on at line 19: bad OBJECT (TRIANGLE) VERTEX Normal Z: expected a number, found 'End'",
     scene(objects=["6 1 1 0 0 0 1 1 1 -", "0 0 0 0 0 1  1 0 0 0 0 1  0 1 0 0 0" + M],
           tail=["", "End"]))
# Triangles may take three lines (the SPD writes them so); this one ends with the file.
case("line_short_triangle_eof", "OBJECT (TRIANGLE) triangle needs 18 numbers, line 17 has 6; "
     "reading on at line 18: unexpected end of file: expected OBJECT (TRIANGLE) VERTEX Coord X",
     scene(objects=["6 1 1 0 0 0 1 1 1 -", "0 0 0 0 0 1" + M, "1 0 0 0 0 1"]))
case("line_short_text_header", "OBJECT (TEXT) needs 3 numbers and a file name, line 16 has no "
     "file name; reading on at line 17: unable to open TEXT (1): " + NOT_FOUND,
     scene(objects=["7 1 1" + M, SPHERE]))
TEXT = "7 1 1 - text"
AT = 'AT 0 0 0 "text"'
case("line_short_text_spacing", "TEXT SPACING needs 1 number, line 17 has 0; reading on at line "
     "18: bad TEXT SPACING: expected a number, found 'AT'",
     scene(objects=[TEXT, "SPACING" + M, AT, "", SPHERE]))
case("line_short_text_orientation", "TEXT ORIENTATION needs 9 numbers, line 17 has 8; reading on "
     "at line 18: bad TEXT ORIENTATION: expected a number, found 'AT'",
     scene(objects=[TEXT, "ORIENTATION 1 0 0 0 1 0 0 0" + M, AT, "", SPHERE]))
case("line_short_text_scale", "TEXT SCALE needs 3 numbers, line 17 has 2; reading on at line 18: "
     "bad TEXT SCALE: expected a number, found 'AT'",
     scene(objects=[TEXT, "SCALE 1 1" + M, AT, "", SPHERE]))
case("line_short_text_font", "TEXT FONT needs a file name, line 17 has no file name; reading on "
     "at line 18: unable to open FONT (AT): " + NOT_FOUND,
     scene(objects=[TEXT, "FONT" + M, AT, "", SPHERE]))
case("line_short_text_at", "TEXT AT needs 3 numbers and a quoted string, line 17 has 2; reading "
     "on at line 18: bad TEXT AT: expected a number, found 'AT'",
     scene(objects=[TEXT, "AT 0 0" + M, AT, "", SPHERE]))
# The matrix lacks its last row and takes 1 1 1 0 from the next sphere: singular.
case("line_short_transformation", "TRANSFORMATION needs 18 numbers, line 17 has 14; reading on "
     "at line 18: TRANSFORMATION Matrix not invertible (singular)",
     scene(objects=[SPHERE, "65 0 1 0 0 0 0 1 0 0 0 0 1 0" + M, SPHERE]))
case("line_short_csg", "OBJECT (CSG) needs 5 numbers, line 16 has 4; reading on at line 17: "
     "OBJECT (CSG) OPERATION 4 is above 2",
     scene(objects=["66 0 0 0" + M, "4 1 1 0 0 0 1 0 1 0 1", "66 1", SPHERE, "66 2"]))
# "66" without its code takes the next box's ID, 2: the end of a tree that has no right side.
case("line_short_csg_code", "OBJECT (CSG) needs 2 numbers, line 18 has 1; reading on at line 19: "
     "invalid CSG NODE (no right subtree)",
     scene(objects=["66 0 0 0 0", SPHERE, "66" + M, "2 1 1 0 0 0 1 1 1", SPHERE, "66 2"]))
case("line_short_list", "OBJECT (LIST) needs 4 numbers, line 16 has 2; reading on at line 17: "
     "OBJECT (LIST) SURFACE ID 2 is above 1",
     scene(objects=["67 0" + M, "2 1 1 0 0 0 1 1 1", SPHERE, SPHERE, "67 1"]))
case("line_short_inline_texture", "TEXTURE (checker) needs 20 numbers, line 17 has 19; reading "
     "on at line 18: CHECKER SURFACE ID 2 is above 1",
     scene(objects=[SPHERE, "64 1 0 " + IDENT + M, "2 1 1 0 0 0 1 1 1"]), options="w64 h64 t1")
# Marble's colour map name is the next texture's ID.
case("line_short_texture", "TEXTURE (marble) needs 18 numbers and a file name, line 19 has no "
     "file name; reading on at line 20: unable to open COLOR MAP (1): " + NOT_FOUND,
     scene(tail=TEX + ["4 1 " + IDENT + M, "1 1 " + IDENT + " 1"]), options="w64 h64 t2")
case("line_short_colormap", "COLOR MAP needs 3 numbers, line 2 has 2; reading on at line 3: "
     "bad COLOR MAP Blue: expected a number, found '#'",
     scene(tail=TEX + ["4 1 " + IDENT + " line_short_colormap.map"]), options="w64 h64 t2",
     line=-1, extra={"line_short_colormap.map": ("0 0 0\n1 1\n# the rest\n" +
                                                 "2 2 2\n" * 253, 2)})
# A short record that reads on into a line holding the next record takes that record's first
# numbers and skips the rest of its line: every record after it is one off. A later error, however
# far on, names that record first (as what may have led to it).
SHORT_SURF = "1 0.5 0.5 0.5 0.5 0.5 0.5 0.2 0.2 0.2 20"
def led_to(name, line, message):
    return f"may have led to: {name}.sff:{line}: {message}"
case("line_short_eye_led_to", "EYE POINT needs 3 numbers, line 2 has 2; reading on at line 3 " +
     led_to("line_short_eye_led_to", 5, "bad UP VECTOR Z: expected a number, found '-'"),
     with_lines(scene(), {2: "0 0" + M}))
case("line_short_look_led_to", "LOOK POINT needs 3 numbers, line 3 has 2; reading on at line 4 " +
     led_to("line_short_look_led_to", 5, "bad UP VECTOR Z: expected a number, found '-'"),
     with_lines(scene(), {3: "0 0" + M}))
case("line_short_up_led_to", "UP VECTOR needs 3 numbers, line 4 has 2; reading on at line 5 " +
     led_to("line_short_up_led_to", 6,
            "bad HORIZONTAL VIEW Angle: expected a number, found 'Colors'"),
     with_lines(scene(), {4: "0 1" + M}))
case("line_short_background_led_to", "BACK COLOR needs 3 numbers, line 7 has 2; reading on at line "
     "8 " + led_to("line_short_background_led_to", 9,
                   "bad LIGHT AMBIENT Red: expected a number, found 'Lights'"),
     with_lines(scene(), {7: "0.1 0.1" + M}))
# The example: the second of three surfaces swallows the third, so there are two.
case("line_short_surface_led_to", "SURFACE type 1 needs 15 numbers, line 14 has 11; reading on at "
     "line 15 " + led_to("line_short_surface_led_to", 18, "OBJECT (SPHERE) SURFACE ID 3 is above 2"),
     scene(surfaces=[SURF, SHORT_SURF + M, SURF], objects=["1 3 1 0 0 0 1"]))
# A short point light swallows the next light; the error that follows lies in another section.
case("line_short_point_light_led_to", "LIGHT (point) needs 7 numbers, line 10 has 6; reading on at "
     "line 11 " + led_to("line_short_point_light_led_to", 17,
                         "OBJECT (SPHERE) SURFACE ID 2 is above 1"),
     scene(lights=["1 0 10 10 1 1" + M, LIGHT], objects=["1 2 1 0 0 0 1"]))
# A short sphere swallows the list's second member.
case("line_short_sphere_led_to", "OBJECT (SPHERE) needs 7 numbers, line 17 has 6; reading on at "
     "line 18 " + led_to("line_short_sphere_led_to", 19,
                         "invalid LIST (must have at least 2 OBJECTS)"),
     scene(objects=["67 0 0 1", "1 1 1 0 0 0" + M, "1 1 1 2 0 1", "67 1"]))
case("line_short_colormap_led_to", "COLOR MAP needs 3 numbers, line 2 has 2; reading on at line 3 "
     "may have led to: ./line_short_colormap_led_to.map:257: COLOR MAP has 255 entries; it needs "
     "256 lines of R G B",
     scene(tail=TEX + ["4 1 " + IDENT + " line_short_colormap_led_to.map"]), options="w64 h64 t2",
     line=-1, extra={"line_short_colormap_led_to.map": ("0 0 0\n1 1\n2 2 2\n" + "3 3 3\n" * 253,
                                                        2)})
# NFF: numbers run on over line ends too; a short entity reads on to the next one's keyword.
def nff(*entities, view=("from 0 0 10", "at 0 0 0", "up 0 1 0", "angle 60")):
    return "\n".join(["v"] + list(view) + ["f 1 1 1 1 0 1 0 1"] + list(entities)) + "\n"
case("line_short_nff_view_from", "view (v) from needs 3 numbers, line 2 has 2; reading on at line "
     "3: bad EYE POINT Z: expected a number, found 'at'",
     nff("s 0 0 0 1", view=("from 0 0" + M, "at 0 0 0", "up 0 1 0", "angle 60")), ext="nff")
case("line_short_nff_view_up", "view (v) up needs 3 numbers, line 4 has 2; reading on at line 5: "
     "bad UP VECTOR Z: expected a number, found 'angle'",
     nff("s 0 0 0 1", view=("from 0 0 10", "at 0 0 0", "up 0 1" + M, "angle 60")), ext="nff")
case("line_short_nff_view_angle", "view (v) angle needs 1 number, line 5 has 0; reading on at "
     "line 6: bad view angle: expected a number, found 'f'",
     nff("s 0 0 0 1", view=("from 0 0 10", "at 0 0 0", "up 0 1 0", "angle" + M)), ext="nff")
case("line_short_nff_view_resolution", "view (v) resolution needs 2 numbers, line 6 has 1; "
     "reading on at line 7: bad view resolution height: expected a whole number, found 'f'",
     nff("s 0 0 0 1", view=("from 0 0 10", "at 0 0 0", "up 0 1 0", "angle 60",
                            "resolution 512" + M)), ext="nff")
case("line_short_nff_background", "background (b) needs 3 numbers, line 1 has 2; reading on at "
     "line 2: bad BACK COLOR Blue: expected a number, found 'v'",
     "b 0 0" + M + "\n" + nff("s 0 0 0 1"), ext="nff")
case("line_short_nff_light", "light (l) needs 3 numbers, line 7 has 2; reading on at line 8: bad "
     "LIGHT Z: expected a number, found 's'", nff("l 0 10" + M, "s 0 0 0 1"), ext="nff")
case("line_short_nff_fill", "fill (f) needs 8 numbers, line 7 has 7; reading on at line 8: bad "
     "index of refraction: expected a number, found 's'",
     nff("f 1 1 1 1 0 1 0" + M, "s 0 0 0 1"), ext="nff")
case("line_short_nff_sphere", "sphere (s) needs 4 numbers, line 7 has 3; reading on at line 8: "
     "bad OBJECT (SPHERE) Radius: expected a number, found 's'",
     nff("s 0 0 0" + M, "s 0 2 0 1"), ext="nff")
case("line_short_nff_cone", "cone (c) needs 8 numbers, line 7 has 7; reading on at line 8: bad "
     "OBJECT (CONE) APEX Radius: expected a number, found 's'",
     nff("c 0 0 0 1 0 1 0" + M, "s 0 0 0 1"), ext="nff")
case("line_short_nff_polygon_count", "polygon (p) needs 1 number, line 7 has 0; reading on at "
     "line 8: bad polygon (p) vertex count: expected a whole number, found 's'",
     nff("p" + M, "s 0 0 0 1"), ext="nff")
# A polygon entity spans its vertex lines; the error names its first line and all of them.
case("line_short_nff_polygon", "polygon (p) needs 13 numbers, lines 7-10 have 10; reading on at "
     "line 11: bad OBJECT (POLYGON) VERTEX X: expected a number, found 's'",
     nff("p 4" + M, "0 0 0", "1 0 0", "1 1 0", "s 0 0 0 1"), ext="nff")
case("line_short_nff_patch", "polygonal patch (pp) needs 19 numbers, lines 7-10 have 18; reading "
     "on at line 11: bad OBJECT (TRIANGLE) VERTEX Normal Z: expected a number, found 's'",
     nff("pp 3" + M, "0 0 0 0 0 1", "1 0 0 0 0 1", "0 1 0 0 0", "s 0 0 0 1"), ext="nff")
# --- command line --------------------------------------------------------------------------
case("cli_unknown_option", "unknown option word 'k3'", scene(), options="w64 h64 k3", line=0)
case("cli_width_small", "option w8: 8 must be a whole number from 16 to 65535", scene(),
     options="w8 h64", line=0)

os.makedirs(OUT, exist_ok=True)
rows = []
names = set()
for name, options, expect, text, line, extra, ext in cases:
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
    with open(os.path.join(OUT, f"{name}.{ext}"), "w") as f:
        f.write(text)
    where = f"{name}.{ext}:{line}"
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
