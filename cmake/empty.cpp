// DEV
