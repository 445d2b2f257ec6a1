"""kinechain.sensing: detections resolved into robot frames, projection into images, the
time buffer, and first-order covariance, all taking the configuration as a state.

Modules, one concept each: ``resolve`` (:func:`~kinechain.sensing.resolve.resolve`, one
function for points and :class:`~kinechain.sensing.resolve.Pixels`) on ``lookup``,
``roundtrip``, ``propagation``, ``noise`` (``Noise``) and ``result`` (``Resolution``);
``project`` (``project``, ``Projection``); ``states`` (``States``: one configuration per
detection); ``timebuffer`` (``StateBuffer``, whose ``at(stamp)`` is a state) on ``samples``
and ``stamps``; ``covariance``. The camera model and the sensor record are
:mod:`kinechain.camera`, below.

The functions are re-exported as ``kinechain.resolve`` and ``kinechain.project``
(``kinechain.sensing.resolve`` and ``kinechain.sensing.project`` stay the modules).
"""
