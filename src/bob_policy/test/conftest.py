"""Fixtures the policy tests share."""
import shutil
from pathlib import Path

import pytest

from bob_policy.checkpoints.checkpoint import read_meta, write_meta


@pytest.fixture
def policy_copy(tmp_path):
    """copy(folder, edit=None): a copy of a policy folder under the test's tmp_path,
    its policy.json passed through `edit(meta)` (in place) when given: a policy made
    incomplete or wrong for a refusal test, the shipped or trained one untouched."""
    def copy(folder: Path, edit=None) -> Path:
        out = tmp_path / "copy"
        shutil.copytree(folder, out)
        if edit is not None:
            meta = read_meta(out)
            edit(meta)
            write_meta(out, meta)
        return out
    return copy
