#!/usr/bin/env python3
"""Validate modelDescription.xml files with fmpy: the FMI 2.0 or FMI 3.0 XSD (by the file's
fmiVersion), variable names, causality / variability / initial combinations, start values,
units, and ModelStructure completeness (Outputs and InitialUnknowns); for FMI 3.0 also
fmpy's rules of exactly one independent variable and unique value references.

    python3 modelDescription/tests/validate_xml.py FILE.xml [FILE.xml ...]
    python3 modelDescription/tests/validate_xml.py        # writes the sample tables' XML (2.0 and 3.0) via cargo, then validates them

Exit status: 0 all valid, 1 problems found, 2 fmpy missing (nothing was validated).
"""
import os
import subprocess
import sys
import tempfile


def validate(path):
    from fmpy.model_description import read_model_description, ValidationError
    try:
        md = read_model_description(path, validate=True, validate_variable_names=True,
                                    validate_model_structure=True)
    except ValidationError as e:
        return list(e.problems)
    except Exception as e:  # XML not even readable
        return [f"{type(e).__name__}: {e}"]
    problems = []
    if md.fmiVersion not in ("2.0", "3.0"):
        problems.append(f"fmiVersion is {md.fmiVersion!r}")
    if not md.guid:
        problems.append("no guid / instantiationToken")
    if md.coSimulation is None:
        problems.append("no CoSimulation element")
    return problems


def main(argv):
    try:
        import fmpy  # noqa: F401
    except ImportError:
        print("SKIPPED: fmpy is not installed (pip install fmpy); nothing was validated")
        return 2
    files = argv[1:]
    tmp = None
    if not files:
        tmp = tempfile.mkdtemp(prefix="lv-md-")
        cs, me = os.path.join(tmp, "cs.xml"), os.path.join(tmp, "me.xml")
        cs3, me3 = os.path.join(tmp, "cs3.xml"), os.path.join(tmp, "me3.xml")
        root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
        env = dict(os.environ, LV_MD_XML_OUT=cs, LV_MD_XML_OUT_ME=me,
                   LV_MD_XML3_OUT=cs3, LV_MD_XML3_OUT_ME=me3)
        # --workspace --release: the test binary `cargo test --workspace --release` built
        # (nothing compiled again); its modules xml and xml3 write the FMI 2.0 / 3.0 samples.
        subprocess.run(["cargo", "test", "-q", "--workspace", "--release", "--test", "xml_suites",
                        "--", "xml::write_sample_file", "xml3::write_sample_file"], cwd=root, env=env,
                       check=True, stdout=subprocess.DEVNULL)
        missing = [f for f in (cs, me, cs3, me3) if not os.path.exists(f)]
        if missing:
            print(f"FAILED: the write_sample_file tests did not write {missing}")
            return 1
        files = [cs, me, cs3, me3]
    failed = 0
    for f in files:
        problems = validate(f)
        if problems:
            failed += 1
            print(f"FAILED {f}:")
            for p in problems:
                print(f"  - {p}")
        else:
            print(f"ok {f}")
    print(f"{len(files) - failed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
