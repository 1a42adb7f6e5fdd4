#!/usr/bin/env python3
"""Keeps README "Architecture" true: every #include of every source file in a module's
folder, and every library on the link line of every project target, must be in that
module's "may use" column and not in its "must never use" column.

  check_architecture.py --source-dir DIR [--link-lines FILE]

The link lines (target, source folder, libraries) are written by CMake at generate time
(cmake/LfcArchitecture.cmake). Standard-library only, so it runs wherever CMake does.
"""
import argparse
import os
import re
import sys

SOURCE_EXTENSIONS = (".h", ".hpp", ".cpp", ".cc", ".cu", ".cuh")

# Angled includes of third-party libraries, by the name the map uses. Anything else in
# angle brackets is a system or standard header (always allowed).
EXTERNAL_INCLUDES = [
    ("GLM", re.compile(r"^glm/")),
    ("json", re.compile(r"^nlohmann/")),
    ("libtiff", re.compile(r"^tiff(io)?\.h$|^tiffconf\.h$")),
    ("libpng", re.compile(r"^png\.h$|^pngconf\.h$")),
    ("VTK", re.compile(r"^vtk[A-Za-z0-9_]*\.h$")),
    ("Qt", re.compile(r"^Q[A-Za-z]+(\.h)?$|^Qt[A-Za-z]*/|^QVTK")),
    ("X11", re.compile(r"^X11/")),
    ("CUDA", re.compile(r"^cuda[A-Za-z0-9_]*\.h$|^cub/|^thrust/|^cooperative_groups|^nv[a-z]*\.h$")),
    ("CLI11", re.compile(r"^CLI/")),
    ("MPI", re.compile(r"^mpi\.h$")),
    ("gtest", re.compile(r"^gtest/|^gmock/")),
]

# Link-line entries: project targets by name prefix, imported libraries by pattern.
EXTERNAL_LIBRARIES = [
    ("GLM", re.compile(r"^lfc_glm$|^glm::")),
    ("json", re.compile(r"^lfc_json$|^nlohmann_json::")),
    ("libtiff", re.compile(r"^TIFF::")),
    ("libpng", re.compile(r"^PNG::")),
    ("Qt", re.compile(r"^Qt5?::|^VTK::GUISupportQt")),
    ("VTK", re.compile(r"^VTK::")),
    ("X11", re.compile(r"^X11::")),
    ("CUDA", re.compile(r"^CUDA::")),
    ("CLI11", re.compile(r"^lfc_cli11$|^CLI11::")),
    ("MPI", re.compile(r"^MPI::")),
    ("gtest", re.compile(r"^GTest::")),
    (None, re.compile(r"^Threads::Threads$|^-l?pthread$|^dl$|^m$|^mvec$|^rt$")),  # system
]

INCLUDE_RE = re.compile(r'^\s*#\s*include\s*([<"])([^>"]+)[>"]')


def read_map(readme):
    """Rows of the README table: module -> dict(folder, targets, may, never)."""
    rows, in_table = {}, False
    with open(readme, encoding="utf-8") as f:
        for line in f:
            if line.startswith("| module | folder | target | may use | must never use |"):
                in_table = True
                continue
            if not in_table:
                continue
            if not line.startswith("|"):
                break
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            if set(cells[0]) <= set("-: "):
                continue
            if len(cells) != 5:
                raise SystemExit(f"{readme}: architecture row with {len(cells)} cells: {line.strip()}")
            split = lambda c: [x.strip().strip("`") for x in c.split(",") if x.strip()]
            module = cells[0]
            rows[module] = {
                "folders": split(cells[1]),
                "targets": split(cells[2]),
                "may": set(split(cells[3])),
                "never": set(split(cells[4])),
            }
    if not rows:
        raise SystemExit(f"{readme}: no architecture table (| module | folder | target | ...)")
    return rows


def module_of_path(path, modules):
    """The module whose folder holds `path` (the longest folder that does), or None."""
    best, best_len = None, -1
    for name, row in modules.items():
        for folder in row["folders"]:
            folder = folder.rstrip("/") + "/"
            if path.startswith(folder) and len(folder) > best_len:
                best, best_len = name, len(folder)
    return best


def external_of_include(name):
    for lib, pattern in EXTERNAL_INCLUDES:
        if pattern.search(name):
            return lib
    return None


def allowed(row, module, used, path=None):
    """None if `module` may use `used` (a module or library name; `path` the included
    file for file-level entries), else why not."""
    if used == module:
        return None
    if used in row["never"]:
        return "must never use"
    if used in row["may"] or (path is not None and path in row["may"]):
        return None
    return "not in its 'may use'"


def project_tops(modules):
    """The top-level folders that hold modules (vtklfc, cuda, bench, app)."""
    return {folder.split("/")[0] for row in modules.values() for folder in row["folders"]}


def check_coverage(source_dir, modules):
    """Every source file under a module's top-level folder belongs to some module."""
    problems = []
    for top in sorted(project_tops(modules)):
        for root, dirs, files in os.walk(os.path.join(source_dir, top)):
            dirs.sort()
            for fn in sorted(files):
                rel = os.path.relpath(os.path.join(root, fn), source_dir)
                if fn.endswith(SOURCE_EXTENSIONS) and module_of_path(rel, modules) is None:
                    problems.append(f"{rel}: belongs to no module of the map (add a row)")
    return problems


def module_files(source_dir, name, row, modules):
    """(full path, path relative to source_dir) of every source file of module `name`."""
    for folder in row["folders"]:
        for root, dirs, files in os.walk(os.path.join(source_dir, folder)):
            dirs.sort()
            for fn in sorted(files):
                full = os.path.join(root, fn)
                rel = os.path.relpath(full, source_dir)
                # A subfolder with its own row is that row's.
                if fn.endswith(SOURCE_EXTENSIONS) and module_of_path(rel, modules) == name:
                    yield full, rel


def include_problem(name, row, inc, kind, modules):
    """Why module `name` may not include `inc` (kind '"' or '<'), or None."""
    if kind == '"':
        used = module_of_path(inc, modules)
        if used is None:
            if inc.startswith("tests/"):
                return "test code"
            if "/" in inc and inc.split("/")[0] in project_tops(modules):
                return "belongs to no module of the map"
            return None  # a file beside it
    else:
        used = external_of_include(inc)
        if used is None:
            return None  # system or standard header
    why = allowed(row, name, used, inc)
    return f"{used}: {why}" if why else None


def check_includes(source_dir, modules):
    problems = []
    for name, row in modules.items():
        for full, rel in module_files(source_dir, name, row, modules):
            with open(full, encoding="utf-8", errors="replace") as f:
                for lineno, line in enumerate(f, 1):
                    m = INCLUDE_RE.match(line)
                    why = m and include_problem(name, row, m.group(2), m.group(1), modules)
                    if why:
                        problems.append(f"{rel}:{lineno}: {name} includes {m.group(2)} ({why})")
    return problems


def target_matches(patterns, target):
    """Whether `target` is one of a row's targets (a pattern may end in *)."""
    return any(target == p or (p.endswith("*") and target.startswith(p[:-1])) for p in patterns)


def library_of(entry, modules):
    """The map name of one link-line entry; '' for system libraries; None if unknown."""
    for name, row in modules.items():
        if target_matches(row["targets"], entry):
            return name  # the first row of a target shared by several (core for lfc_core)
    for lib, pattern in EXTERNAL_LIBRARIES:
        if pattern.search(entry):
            return lib or ""
    return None


def check_links(link_lines, modules):
    problems = []
    with open(link_lines, encoding="utf-8") as f:
        for line in f:
            parts = line.rstrip("\n").split("\t")
            if len(parts) != 3:
                continue
            target, folder, libs = parts
            name = module_of_path(folder.rstrip("/") + "/", modules)
            if name is None:
                problems.append(f"target {target} (folder {folder}) belongs to no module of the map")
                continue
            # A target shared by several rows (lfc_core and the parts of core) may link
            # what any of them may use, and nothing that all of them must never use.
            rows = [r for r in modules.values() if target_matches(r["targets"], target)]
            if not rows:
                rows = [modules[name]]
            names = {n for n, r in modules.items() if r in rows}
            row = {
                "may": set().union(*(r["may"] for r in rows)) | names,
                "never": set.intersection(*(r["never"] for r in rows)),
            }
            for entry in [e for e in libs.split(";") if e]:
                entry = re.sub(r"^\$<LINK_ONLY:(.*)>$", r"\1", entry)
                if entry.startswith("::@"):
                    # CMake's marker around libraries added from another folder
                    # (target_link_libraries of lfc_engine in cuda/): not a library.
                    continue
                used = library_of(entry, modules)
                if used == "":
                    continue
                if used is None:
                    problems.append(f"target {target} ({name}) links {entry}: a library the map does not know")
                    continue
                why = allowed(row, name, used)
                if why:
                    problems.append(f"target {target} ({name}) links {entry} ({used}): {why}")
    return problems


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--source-dir", required=True)
    ap.add_argument("--link-lines")
    args = ap.parse_args()
    modules = read_map(os.path.join(args.source_dir, "README.md"))
    problems = check_coverage(args.source_dir, modules) + check_includes(args.source_dir, modules)
    if args.link_lines:
        problems += check_links(args.link_lines, modules)
    for p in problems:
        print(p)
    checked = "includes" + (" and link lines" if args.link_lines else "")
    if problems:
        print(f"architecture: {len(problems)} violation(s) of README 'Architecture' ({checked})")
        return 1
    print(f"architecture: {len(modules)} modules, {checked} as README 'Architecture' says")
    return 0


if __name__ == "__main__":
    sys.exit(main())
