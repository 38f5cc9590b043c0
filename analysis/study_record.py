"""Old home of the study record; the record now lives in :mod:`analysis.study.record`.

Kept only so that ``from analysis.study_record import StudyRecord`` (in
``analysis/cli/report_cmd.py`` and notebook 04) works until those import from
:mod:`analysis.study`; delete it then.
"""

from __future__ import annotations

from .study.record import StudyRecord, plot_history

__all__ = ["StudyRecord", "plot_history"]
