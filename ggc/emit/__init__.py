"""The writers of every output format ggc produces: one module per format, one entry shape.

Every module offers ``convert(value, ..., *, options) -> output``: the values it writes come
first, positionally (a rule set, a layout, a report; the simulation results with the run that made
them), every option of the format is keyword-only, and the output is the text (``str``), the
bytes of a rendered drawing (``bytes``), or, for formats made of several files, a
``dict[str, str]`` of texts by file name. ``convert`` writes nothing: the caller decides where
the output goes (``ggc.output.write_output`` is how every command writes it). The JSON outputs
and the comment banners name their format and ``ggc <version>`` through one helper
(:mod:`ggc.emit._header`). Readers stay with their packages (``ggc.rules.serial.from_json``,
``ggc.layout.model.layout_from_json``, ``ggc.sim.results.load_results``).

=========================  =================  ======================================  ==============
format                     module             values                                  output
=========================  =================  ======================================  ==============
rules.json (ggc-rules/1)   ``rules_json``     ``RuleSet`` (``chunks`` streams it)     ``str``
rules drawn (DOT, SVG, …)  ``dot``            ``RuleSet``                             ``bytes``
BioNetGen (BNGL)           ``bngl``           ``ggc.model.species.Network``           ``str``
Kappa                      ``kappa``          ``ggc.model.species.Network``           ``str``
PRISM                      ``prism``          ``ggc.model.chain.Chain``               ``str``
JANI                       ``jani``           ``ggc.model.chain.Chain``               ``str``
firmware (C, JSON, size)   ``firmware``       ``FirmwareTables`` (``build_tables``)   ``dict``
layout (ggc-layout/1)      ``layout_json``    ``ggc.layout.model.Layout``             ``str``
layout drawn (SVG)         ``layout_svg``     ``ggc.layout.model.Layout``             ``str``
sim results (ggc-sim/1)    ``sim_results``    ``RunSpec``, its ``TrialResult`` list   ``str``
verify report, text        ``verify_text``    ``ggc.verify.report.Report``            ``str``
verify report, ggc-verify  ``verify_json``    ``ggc.verify.report.Report``            ``str``
verify report, JUnit XML   ``verify_junit``   ``ggc.verify.report.Report``            ``str``
verify traces (DOT files)  ``verify_dot``     ``ggc.verify.report.Report``            ``dict``
analyze report, text       ``analyze_text``   ``ggc.analyze.report.AnalysisReport``   ``str``
analyze report, JSON       ``analyze_json``   ``ggc.analyze.report.AnalysisReport``   ``str``
=========================  =================  ======================================  ==============
"""
