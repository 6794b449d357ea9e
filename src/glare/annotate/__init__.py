"""Human-in-the-loop annotator: a local web page to review relations and repair failed plans.

``glare annotate PATH`` opens it. The library parts are usable on their own:
:class:`AnnotationSession` (edits, undo, journal, lossless saves), :func:`propose_relation`
(two picked faces -> a relation), :func:`failure_report` / :func:`headline` / :func:`replan`
(the failure loop), :class:`AnnotatorLock` (one annotator per file) and :func:`make_server`
(the HTTP server, 127.0.0.1 only).

Examples
--------
>>> import pathlib, tempfile
>>> from glare import examples, read_relations
>>> path = pathlib.Path(tempfile.mkdtemp()) / "stack.relations.json"
>>> session = AnnotationSession.open(examples.load("stack"), path, initial=examples.truth("stack"))
>>> state = session.apply({"op": "reject", "id": "r0"}, base_version=0)
>>> [r["status"] for r in state["relations"]]
['rejected', 'pending']
>>> _ = session.save(base_version=1)
>>> [r.parts for r in read_relations(path)]
[('top', 'middle')]
"""

from .failure import blocked_cones, failure_report, headline, replan
from .lock import AnnotatorLock, lock_path
from .propose import Proposal, propose_relation
from .scene import encode_scene
from .server import HOST, TOKEN_HEADER, AnnotatorApp, make_server
from .session import AnnotationSession, backup_path, journal_path

__all__ = [
    "AnnotationSession", "journal_path", "backup_path",
    "AnnotatorLock", "lock_path",
    "Proposal", "propose_relation",
    "failure_report", "headline", "blocked_cones", "replan",
    "encode_scene",
    "HOST", "TOKEN_HEADER", "AnnotatorApp", "make_server",
]
