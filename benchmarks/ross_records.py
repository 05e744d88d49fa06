"""Where the ROSS-made records live (no ROSS import: read by the project's venv and written
by ``ross_cases.py`` in ROSS's)."""


def record_name(index: int, realization: int = 0) -> str:
    """The file of case ``index``'s record, draw ``realization`` of its forces and noise
    (realization 0: ``case_K.npz``)."""
    return f'case_{index}.npz' if realization == 0 else f'case_{index}_r{realization}.npz'
