preprocess: [1, 2]
unknown_key: 3
