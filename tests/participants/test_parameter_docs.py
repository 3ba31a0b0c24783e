"""Issue 19 item 4 / SYSTEM.md §5: every ``[participants]`` key is documented in
docs/participants.md with its default, unit and source ([P] paper, [R] published, [M] commonly
cited, [D] engineering estimate, [B] bench measurement, [A] assumption)."""
import dataclasses
import re
from pathlib import Path

from myotact.config import ParticipantsConfig

DOC = Path(__file__).resolve().parents[2] / "docs" / "participants.md"
ROW = re.compile(r"^\| `([a-z_0-9]+)` \| ([^|]+) \| ([^|]+) \| [^|]+ \| ([^|]+) \|$", re.M)


def test_every_participants_key_has_a_documented_default_unit_and_source():
    rows = {m.group(1): m.groups()[1:] for m in ROW.finditer(DOC.read_text())}
    for f in dataclasses.fields(ParticipantsConfig):
        assert f.name in rows, f"{f.name}: no row in docs/participants.md"
        default, unit, source = (x.strip() for x in rows[f.name])
        want = str(f.default).lower() if isinstance(f.default, bool) else f.default
        if isinstance(f.default, bool) or isinstance(f.default, str):
            assert default == str(want), (f.name, default, want)
        else:
            assert float(default) == float(f.default), (f.name, default, f.default)
        assert unit == f.metadata["unit"], (f.name, unit, f.metadata["unit"])
        assert re.search(r"\[(P|R|M|D|B|A)\]", source), (f.name, source)
