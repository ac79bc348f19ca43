"""Meshes go to a cache folder of the user's own that no Python import can mistake for the
package, never to a predictable shared path."""

import os
import stat
import subprocess
import sys

import pytest

from cegis.runtime.sim import meshes


@pytest.fixture
def fresh_cache(monkeypatch, tmp_path):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    meshes.cache_folder.cache_clear()
    yield tmp_path / "cache"
    meshes.cache_folder.cache_clear()


def test_meshes_are_written_once_to_a_private_per_user_cache(fresh_cache):
    path = meshes.mesh_file("box", "v 0 0 0\n")
    assert path.parent == fresh_cache / meshes.FOLDER and path.read_text() == "v 0 0 0\n"
    mode = path.parent.stat().st_mode
    assert stat.S_IMODE(mode) == 0o700 and path.parent.stat().st_uid == os.getuid()
    assert meshes.mesh_file("box", "v 0 0 0\n") == path  # the same content, the same file
    assert meshes.mesh_file("box", "v 1 0 0\n") != path
    assert not path.parent.name.isidentifier()  # `import <name>` can never find it


def test_python_run_next_to_the_cache_still_imports_the_package(fresh_cache):
    meshes.mesh_file("box", "v 0 0 0\n")
    done = subprocess.run(
        [sys.executable, "-c", "import cegis.runtime, sys; print(cegis.runtime.__file__)"],
        cwd=fresh_cache,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 0 and done.stdout.strip().endswith("__init__.py")


def test_a_cache_folder_others_may_write_to_is_not_used(fresh_cache):
    shared = fresh_cache / meshes.FOLDER
    shared.mkdir(parents=True)
    shared.chmod(0o777)
    path = meshes.mesh_file("box", "v 0 0 0\n")
    assert path.parent != shared and not list(shared.iterdir())
    assert stat.S_IMODE(path.parent.stat().st_mode) == 0o700  # a private temporary folder
