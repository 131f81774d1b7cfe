"""Stage 2, the initial state: where every grain starts (placement, deposited beds, the rough fixed layer),
made once per run and passed down."""
