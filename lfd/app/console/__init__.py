"""The human's green light (:mod:`.confirm`) and the operator console in the browser: the page (:mod:`.page`),
its door (:mod:`.gate`), what it draws (:mod:`.scene`), the checks in words (:mod:`.checks`), its settings
(:mod:`.settings`), and the page as an observer of the online phase's steps (:mod:`.observer`)."""
