"""Infrastructure every layer may use, with no import of the rest of the package: atomic writes and file locks
(`atomic`), argument checks (`checks`), SIGTERM as Ctrl-C (`interrupt`), freed memory kept (`memory`), run
folder names (`naming`, `launchers`), the training progress bar (`progress`). See docs/reliability.md."""
