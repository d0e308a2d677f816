"""Photos: EXIF import, matching to snapshots, composites, tagged copies and Hugin projects.

`exif` reads the photos' headers (no pixel decoding), `matching` pairs them with the walk's
snapshots, `photowalk` joins both to a processed route, `composite` places a viewpoint's
photos by their orientation, `tagging` (with `jpeg` and `xmp`) writes tagged copies, `pto`,
`hugin` and `hugin_refine` read, write and refine Hugin projects.
"""
