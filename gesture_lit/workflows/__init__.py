"""What the commands do, each a workflow over the domain (`gesture_lit.data`, `gesture_lit.models`,
`gesture_lit.eval`): train and evaluate a run (`training`, with the trained-model store `store` and checkpoints
read as data `checkpoint`), generate for speech (`inference`, `export`, `render`, `coverage`), build Table 1
(`table`), score files (`score`), learning curves (`curves`), reports (`report`), ship a model (`ship`)."""
