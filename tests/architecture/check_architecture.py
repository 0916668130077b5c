#!/usr/bin/env python3
"""The layering and function-size rules of docs/architecture.md, checked over the source tree.

1. A module includes only headers of its own layer or the layers below it:
   core -> gpu -> bake -> engine (samples and tests may include any).
2. No function in core/, gpu/, bake/, engine/ or samples/ is longer than MAX_LINES lines, unless the
   comment above it has a line starting with "// Long:" that says why.

Prints every violation as file:line and exits 1 when there is one. Usage: check_architecture.py ROOT
"""
import pathlib
import re
import sys

LAYERS = ["core", "gpu", "bake", "engine"]
MAX_LINES = 120
INCLUDE = re.compile(r'^\s*#\s*include\s*[<"]pelt/(\w+)/')
# A function definition's first line: a name followed by '(' and, at the end of the signature, '{'.
# Lambdas and control statements are excluded by the keywords and the '=' check.
SIGNATURE = re.compile(r'^[A-Za-z_].*\b([A-Za-z_][\w:~]*)\s*\(')
CONTROL = {"if", "for", "while", "switch", "catch", "return", "else", "do"}


def layering(root: pathlib.Path) -> list[str]:
    problems = []
    for rank, layer in enumerate(LAYERS):
        above = set(LAYERS[rank + 1:])
        for path in sorted((root / layer).rglob("*")):
            if path.suffix not in {".h", ".cpp"}:
                continue
            for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
                match = INCLUDE.match(line)
                if match and match.group(1) in above:
                    problems.append(f"{path.relative_to(root)}:{number}: layer '{layer}' includes "
                                    f"pelt/{match.group(1)}/, a layer above it")
    return problems


def has_reason(lines: list[str], first: int) -> bool:
    """Whether the comment block right above line `first` (template lines skipped) has a "// Long:" line."""
    index = first - 1
    while index >= 0 and lines[index].strip().startswith("template"):
        index -= 1
    while index >= 0 and lines[index].strip().startswith("//"):
        if lines[index].strip().startswith("// Long:"):
            return True
        index -= 1
    return False


def long_functions(root: pathlib.Path) -> list[str]:
    problems = []
    for folder in LAYERS + ["samples"]:
        for path in sorted((root / folder).rglob("*.cpp")) + sorted((root / folder).rglob("*.h")):
            lines = path.read_text(encoding="utf-8").splitlines()
            # One entry per open brace: True for a namespace's (which does not nest a function deeper).
            braces: list[bool] = []
            start = None  # (line index, name, brace depth) of the function being measured
            for index, line in enumerate(lines):
                code = re.sub(r'//.*', '', re.sub(r'"(\\.|[^"\\])*"', '""', line))
                code = re.sub(r"'(\\.|[^'\\])'", "''", code)
                code_depth = sum(1 for b in braces if not b)  # braces that are not namespaces'
                if start is None and code_depth <= 1 and code.rstrip().endswith("{") and \
                        not re.match(r'^\s*namespace\b', code):
                    # The signature may span lines: look back to the line holding the name.
                    back = index
                    while back > 0 and not SIGNATURE.match(lines[back]) and lines[back - 1].strip() and \
                            not lines[back - 1].rstrip().endswith((";", "}", "{")) and index - back < 6:
                        back -= 1
                    match = SIGNATURE.match(lines[back].strip())
                    text = " ".join(l.strip() for l in lines[back:index + 1])
                    if match and match.group(1).split("::")[-1] not in CONTROL and \
                            " = " not in text.split("(")[0] and \
                            not re.match(r'^\s*(struct|class|enum|union)\b', lines[back]):
                        start = (back, match.group(1), len(braces))
                for char in code:
                    if char == "{":
                        braces.append(bool(re.match(r'^\s*namespace\b', code)))
                    elif char == "}" and braces:
                        braces.pop()
                if start is not None and len(braces) <= start[2]:
                    length = index - start[0] + 1
                    if length > MAX_LINES and not has_reason(lines, start[0]):
                        problems.append(f"{path.relative_to(root)}:{start[0] + 1}: {start[1]} is {length} lines "
                                        f"(more than {MAX_LINES}, and no '// Long:' reason above it)")
                    start = None
    return problems


def main() -> int:
    root = pathlib.Path(sys.argv[1]).resolve()
    problems = layering(root) + long_functions(root)
    for problem in problems:
        print(problem)
    print(f"architecture: {len(problems)} problem(s)")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
