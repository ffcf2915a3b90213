"""How a frame is driven: the pose read (``pose_reading``), the database compiled and evaluated
(``runtime``), and the two backends that set the key values: Python frame handlers
(``python_backend``, with ``key_relay`` carrying their ratios to the keys) and native drivers
(``native_backend``); one registry of app handlers for both (``app_handlers``); baking the
result to keyframes (``baking``)."""
