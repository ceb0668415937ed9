"""The run log: every tick of a run to one MCAP file that Foxglove opens as is, and back.

- `RunLogger` (writer.py) writes a run; `collect_environment_metadata()` gives package versions
  and the git revision for its metadata.
- `read_log` (reader.py) reads a log back into a `RunLog`, also after a crash or damage.
- topics.py is the table of every topic; summarise.py keeps large values small; foxglove.py and
  json_messages.py build the messages; timeline.py and render.py explain a log (`executive replay`).
"""

from executive.runlog.reader import (
    DecisionRecord,
    LoggedMessage,
    LogReadError,
    NotMcapError,
    PerceptionRecord,
    RunLog,
    TickRecord,
    read_log,
)
from executive.runlog.topics import TOPICS, Topic
from executive.runlog.writer import RunLogger, collect_environment_metadata, default_log_path

__all__ = [
    "TOPICS",
    "DecisionRecord",
    "LogReadError",
    "LoggedMessage",
    "NotMcapError",
    "PerceptionRecord",
    "RunLog",
    "RunLogger",
    "TickRecord",
    "Topic",
    "collect_environment_metadata",
    "default_log_path",
    "read_log",
]
