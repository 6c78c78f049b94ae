"""The optional dependencies (setup.cfg extras): bench needs matplotlib, batch needs
dask[distributed]; rendering and playing need neither, and a missing one is one line
naming the extra to install."""
import subprocess
import sys

import pytest

from helpers import SCENES
from hrtgl.errors import HrtglError

# Run with matplotlib and dask unimportable (None in sys.modules makes `import` fail).
WITHOUT = "import sys\nfor name in ('matplotlib', 'dask', 'distributed'):\n    sys.modules[name] = None\n"


def test_bench_names_its_extra(monkeypatch):
    from hrtgl import bench
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    with pytest.raises(HrtglError, match=r"^hrtgl bench draws its charts with matplotlib, which is not installed: "
                                         r"pip install 'hrtgl\[bench\]'$"):
        bench.pyplot()


def test_batch_names_its_extra(monkeypatch, tmp_path):
    from hrtgl import distributed
    monkeypatch.setitem(sys.modules, "dask", None)
    monkeypatch.setitem(sys.modules, "dask.distributed", None)
    with pytest.raises(HrtglError, match=r"^hrtgl batch needs dask\[distributed\], which is not installed: "
                                         r"pip install 'hrtgl\[batch\]'$"):
        distributed.run_batch(None, range(1), tmp_path / "out")
    assert not (tmp_path / "out").exists()   # refused before the output folder is made


def test_render_and_play_need_neither(tmp_path):
    code = WITHOUT + (
        "import hrtgl.player, hrtgl.quilts\n"
        "from hrtgl.cli import main\n"
        f"sys.exit(main(['render', {str(SCENES / 'knot.toml')!r}, '--display', 'test-small', '--views', '4',\n"
        f"              '--view-size', '64x48', '--out', {str(tmp_path / 'o')!r}]))\n")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    assert (tmp_path / "o" / "panel_0000.png").is_file()
