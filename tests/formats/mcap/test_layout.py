"""The KinematicState schema: the shipped .proto parsed at run time equals protoc."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from google.protobuf import descriptor_pb2

import rotframes
from rotframes.formats.mcap.layout import (
    file_descriptor,
)


# -- schema ------------------------------------------------------------------------------
def test_runtime_descriptor_equals_protoc(tmp_path: Path) -> None:
    pytest.importorskip("grpc_tools")
    src = Path(rotframes.__file__).parent / "formats" / "mcap" / "kinematic_state.proto"
    (tmp_path / "rotframes").mkdir()
    shutil.copy(src, tmp_path / "rotframes" / "kinematic_state.proto")
    out = tmp_path / "set.pb"
    subprocess.run([sys.executable, "-m", "grpc_tools.protoc", f"-I{tmp_path}",
                    f"--descriptor_set_out={out}", "rotframes/kinematic_state.proto"],
                   check=True, capture_output=True, timeout=60)
    protoc = descriptor_pb2.FileDescriptorSet.FromString(out.read_bytes()).file[0]
    assert protoc == file_descriptor()
