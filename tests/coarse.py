"""Test helper: case files with the maneuver on a coarse grid, for the tests of plumbing."""

from pathlib import Path


def coarse_case(src, dest, name, intervals=8):
    """
    The case file SRC renamed NAME, with its maneuver on INTERVALS grid intervals, written to DEST.

    For the tests of plumbing (maps on MPI ranks, interrupts, resumes): the same constraints, a
    maneuver NLP that builds and solves in a fraction of the time of the default grid's.
    """
    text = Path(src).read_text()
    head = f'name = "{Path(src).stem}"'
    assert head in text, head
    text = text.replace(head, f'name = "{name}"')
    lines = text.splitlines()
    k = [i for i, ln in enumerate(lines) if ln.startswith('maneuver = {')]
    assert len(k) == 1 and 'intervals' not in lines[k[0]], src
    lines[k[0]] = lines[k[0]].rstrip().removesuffix('}').rstrip() + f', intervals = {intervals} }}'
    path = Path(dest) / f'{name}.toml'
    path.write_text('\n'.join(lines) + '\n')
    return path
